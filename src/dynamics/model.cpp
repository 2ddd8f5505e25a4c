#include "dynamics/model.hpp"

#include <algorithm>
#include <cmath>
#include <deque>
#include <exception>
#include <fstream>
#include <iomanip>
#include <sstream>

#include <fmt/format.h>

#include "core/atomic_file.hpp"
#include "core/error.hpp"
#include "core/limits.hpp"
#include "core/log.hpp"
#include "core/text.hpp"
#include "dynamics/arhmm.hpp"
#include "dynamics/backoff.hpp"
#include "dynamics/brand.hpp"
#include "dynamics/dpds.hpp"
#include "dynamics/hmm.hpp"
#include "dynamics/motion_filter.hpp"
#include "dynamics/parameters.hpp"
#include "dynamics/residual_process.hpp"
#include "dynamics/slds.hpp"

namespace lipmotion::dynamics {
namespace fs = std::filesystem;
namespace {

constexpr std::string_view kFormat = "lipmotion-dynamics";
// Version 2 added the optional "motion_filter", version 3 the optional "residual_process", version
// 4 the optional "audio_conditioning"; older files (without them) still load. A file says the
// lowest version that has what it holds, so that a model without audio conditioning still loads
// in the programs that read version 3.
constexpr int kVersion = 4;
constexpr int kVersionWithoutAudioConditioning = 3;

constexpr FilterTiming filter_timing(Generation generation) {
  return generation == Generation::live ? FilterTiming::live : FilterTiming::offline;
}

// The most features per frame a dynamics model has: several times any face parameterisation, and
// a bound on what a model file and the generation of a bounded duration can ask for.
constexpr Eigen::Index kMaxDim = 1024;
constexpr std::array<std::string_view, 5> kKindNames = {"dpds", "slds", "brand", "hmm", "arhmm"};

std::string track_name(std::span<const fs::path> sources, std::size_t index) {
  return index < sources.size() ? sources[index].string() : "track " + std::to_string(index + 1);
}

}  // namespace

std::string_view kind_name(ModelKind kind) { return kKindNames[static_cast<std::size_t>(kind)]; }

ModelKind parse_kind(std::string_view name) {
  for (std::size_t k = 0; k < kKindNames.size(); ++k)
    if (kKindNames[k] == name) return static_cast<ModelKind>(k);
  throw UsageError("unknown model kind '" + std::string(name) + "' (expected dpds, slds, brand, hmm or arhmm)");
}

void FitOptions::validate() const {
  if (min_phone_frames < 2) throw UsageError("--min-phone-frames must be at least 2");
  if (min_first_frames < 1) throw UsageError("--min-first-frames must be at least 1");
  if (!(variance_floor > 0.0 && variance_floor < 1.0)) throw UsageError("--variance-floor must lie in (0, 1)");
  if (max_iterations < 1 || max_iterations > 100000) throw UsageError("--iterations must lie in [1, 100000]");
  if (!(tolerance >= 0.0 && tolerance < 1.0)) throw UsageError("--tolerance must lie in [0, 1)");
  if (!(regularisation >= 0.0 && regularisation <= 1e6)) throw UsageError("--regularisation must lie in [0, 1e6]");
  if (threads > 256) throw UsageError("--threads must be at most 256");
  motion_filter.validate();
  residual.validate();
  audio.validate();
}

nlohmann::json FitOptions::to_json() const {
  nlohmann::json out = {{"min_phone_frames", min_phone_frames},
                        {"min_first_frames", min_first_frames},
                        {"variance_floor", variance_floor},
                        {"max_iterations", max_iterations},
                        {"tolerance", tolerance},
                        {"full_transition", full_transition},
                        {"full_covariance", full_covariance},
                        {"regularisation", regularisation}};
  out["per_phone_output_noise"] =
      per_phone_output_noise ? nlohmann::json(*per_phone_output_noise) : nlohmann::json(nullptr);
  out["motion_filter"] = {{"enabled", motion_filter.enabled},
                          {"past", motion_filter.past},
                          {"future", motion_filter.future},
                          {"velocity_target", motion_filter.velocity_target},
                          {"acceleration_target", motion_filter.acceleration_target},
                          {"variance_target", motion_filter.variance_target}};
  out["residual_process"] = {{"enabled", residual.enabled}, {"order", residual.order}, {"share", residual.share}};
  out["audio_conditioning"] = audio.to_json();
  return out;
}

void DynamicsModel::fit(std::span<const track::Track> tracks, const FitOptions& options,
                        std::span<const fs::path> sources) {
  options.validate();
  if (tracks.empty()) throw Error("no training tracks");
  const Eigen::Index d = tracks.front().dim();
  if (d == 0) throw Error("track has no feature columns", track_name(sources, 0));
  if (d > kMaxDim)
    throw Error(fmt::format("track has {} feature columns, more than a dynamics model takes ({})", d, kMaxDim),
                track_name(sources, 0));
  std::vector<track::Track> relabelled(tracks.begin(), tracks.end());
  for (std::size_t i = 0; i < tracks.size(); ++i) {
    const track::Track& track = tracks[i];
    const std::string name = track_name(sources, i);
    if (track.frames() == 0) throw Error("track has no frames", name);
    if (track.dim() != d)
      throw Error("track has " + std::to_string(track.dim()) + " features per frame but " + track_name(sources, 0) +
                      " has " + std::to_string(d),
                  name);
    if (!(track.fps == tracks.front().fps))
      throw Error("track is at " + track.fps.to_string() + " fps but " + track_name(sources, 0) + " is at " +
                      tracks.front().fps.to_string() + " fps (the dynamics depend on the frame rate)",
                  name);
    if (static_cast<Eigen::Index>(track.phones.size()) != track.features.rows())
      throw Error("track has a different number of phones and feature rows", name);
    for (std::size_t t = 0; t < track.frames(); ++t) {
      if (track.phones[t] >= phonetics::kPhoneCount)
        throw Error("frame " + std::to_string(t) + " has no phone label (train needs labelled tracks)", name);
      for (Eigen::Index k = 0; k < d; ++k)
        if (!std::isfinite(track.features(static_cast<Eigen::Index>(t), k)))
          throw Error("frame " + std::to_string(t) + " feature y" + std::to_string(k) + " is not a finite number",
                      name);
    }
  }
  parents_ = choose_parents(count_frames(tracks), options.min_phone_frames);
  for (track::Track& track : relabelled)
    for (phonetics::PhoneId& phone : track.phones) phone = parents_[phone];
  dim_ = d;
  fps_ = tracks.front().fps;
  motion_filter_.reset();
  residual_.reset();
  audio_conditioning_.reset();
  fit_parameters(relabelled, options);
  MotionFilterOptions filter = options.motion_filter;
  if (options.residual.enabled) {
    const double kept = std::sqrt(1.0 - options.residual.share);
    filter.velocity_target *= kept;
    filter.acceleration_target *= kept;
    filter.variance_target *= kept;
  }
  if (filter.enabled) fit_motion_filter(relabelled, filter);
  if (options.residual.enabled) fit_residual(relabelled, options.residual, options.motion_filter.velocity_target);
}

namespace {

// Each frame's phone's mean face over the tracks: the spread of the real tracks the phones explain,
// which the motion filter's variance bound holds the paths to.
std::vector<FeatureMatrix> phone_mean_faces(std::span<const track::Track> tracks) {
  const Eigen::Index d = tracks.front().dim();
  Eigen::MatrixXd sums = Eigen::MatrixXd::Zero(phonetics::kPhoneCount, d);
  Eigen::VectorXd counts = Eigen::VectorXd::Zero(phonetics::kPhoneCount);
  for (const track::Track& track : tracks)
    for (std::size_t t = 0; t < track.frames(); ++t) {
      sums.row(track.phones[t]) += track.features.row(static_cast<Eigen::Index>(t));
      counts[track.phones[t]] += 1.0;
    }
  std::vector<FeatureMatrix> faces;
  faces.reserve(tracks.size());
  for (const track::Track& track : tracks) {
    FeatureMatrix face(track.features.rows(), d);
    for (std::size_t t = 0; t < track.frames(); ++t)
      face.row(static_cast<Eigen::Index>(t)) = sums.row(track.phones[t]) / counts[track.phones[t]];
    faces.push_back(std::move(face));
  }
  return faces;
}

}  // namespace

void DynamicsModel::fit_motion_filter(std::span<const track::Track> tracks, const MotionFilterOptions& options) {
  std::vector<FeatureMatrix> paths, real;
  paths.reserve(tracks.size());
  real.reserve(tracks.size());
  for (const track::Track& track : tracks) {
    paths.push_back(mean_trajectory(track.phones));
    real.push_back(track.features);
  }
  // Without the variance bound the spread is not used: no copy of the tracks' mean faces.
  const std::vector<FeatureMatrix> spread =
      options.variance_target > 0.0 ? phone_mean_faces(tracks) : std::vector<FeatureMatrix>();
  motion_filter_ = std::make_shared<const MotionFilter>(MotionFilter::fit(paths, real, options, spread));
}

void DynamicsModel::fit_residual(std::span<const track::Track> tracks, const ResidualOptions& options,
                                 double velocity_target) {
  std::vector<FeatureMatrix> paths, real;
  paths.reserve(tracks.size());
  real.reserve(tracks.size());
  for (const track::Track& track : tracks) {
    const FeatureMatrix path = mean_trajectory(track.phones);
    paths.push_back(motion_filter_ ? motion_filter_->apply(path) : path);
    real.push_back(track.features);
  }
  residual_ = std::make_shared<const ResidualProcess>(ResidualProcess::fit(paths, real, options, velocity_target));
}

std::vector<phonetics::PhoneId> DynamicsModel::resolve(std::span<const phonetics::PhoneId> phones) const {
  std::array<bool, phonetics::kPhoneCount> backed_off{};
  for (std::size_t t = 0; t < phones.size(); ++t) {
    if (phones[t] >= phonetics::kPhoneCount) throw Error("frame " + std::to_string(t) + " has no phone label");
    backed_off[phones[t]] = !is_fitted(parents_, phones[t]);
  }
  std::string names;
  for (std::size_t p = 0; p < phonetics::kPhoneCount; ++p)
    if (backed_off[p]) {
      if (!names.empty()) names += ", ";
      names += std::string(phonetics::phone_name(static_cast<phonetics::PhoneId>(p))) + " -> " +
               describe_backoff(parents_, static_cast<phonetics::PhoneId>(p));
    }
  if (!names.empty()) warn("the model was not fitted on phones it is given: {}", names);
  return rewrite_phones(phones, parents_, backoff_lookahead(fps_));
}

namespace {

// Passes phones to the model's stream after the backoff rewrites (a stream has no whole
// sequence to check in advance): a frame without a phone is an error, and each phone that
// backs off is reported the first time it arrives. Rewritten phones wait in `pending_` and go
// into the model's stream one at a time, as its frames are taken.
class ResolvingStream final : public FrameStream {
 public:
  ResolvingStream(std::unique_ptr<FrameStream> inner, const Parents& parents, std::size_t lookahead)
      : inner_(std::move(inner)), parents_(parents), rewriter_(parents, lookahead) {}
  void push(phonetics::PhoneId phone) override {
    if (phone >= phonetics::kPhoneCount) throw Error("frame " + std::to_string(frames_) + " has no phone label");
    if (!is_fitted(parents_, phone) && !warned_[phone]) {
      warned_[phone] = true;
      warn("the model was not fitted on phone {}: it uses {}", phonetics::phone_name(phone),
           describe_backoff(parents_, phone));
    }
    ++frames_;
    rewriter_.push(phone);
    while (const auto resolved = rewriter_.pop()) pending_.push_back(*resolved);
  }
  void finish() override {
    rewriter_.finish();
    while (const auto resolved = rewriter_.pop()) pending_.push_back(*resolved);
    finishing_ = true;
  }
  bool pop(double* out) override {
    while (!inner_->pop(out)) {
      if (!pending_.empty()) {
        inner_->push(pending_.front());
        pending_.pop_front();
      } else if (finishing_ && !inner_finished_) {
        inner_->finish();
        inner_finished_ = true;
      } else {
        return false;
      }
    }
    return true;
  }
  std::size_t latency() const override { return inner_->latency() + rewriter_.latency(); }

 private:
  std::unique_ptr<FrameStream> inner_;
  Parents parents_;
  BackoffRewriter rewriter_;
  std::deque<phonetics::PhoneId> pending_;
  std::array<bool, phonetics::kPhoneCount> warned_{};
  std::size_t frames_ = 0;
  bool finishing_ = false, inner_finished_ = false;
};

}  // namespace

FeatureMatrix DynamicsModel::most_likely(std::span<const phonetics::PhoneId> phones, Generation generation,
                                         std::uint64_t seed, const FeatureMatrix* audio) const {
  const std::vector<phonetics::PhoneId> resolved = resolve(phones);
  FeatureMatrix path = mean_trajectory(resolved);
  if (generation == Generation::plain) return path;
  if (motion_filter_) path = motion_filter_->apply(path, filter_timing(generation));
  if (audio != nullptr && audio_conditioning_ && adds_audio_conditioning(generation))
    audio_conditioning_->correct(path, *audio, resolved);
  if (adds_residual(generation) && residual_) path = residual_->apply(path, seed);
  return path;
}

void DynamicsModel::fit_audio_conditioning(std::span<const track::Track> tracks, std::span<const FeatureMatrix> audio,
                                           const AudioConditioningOptions& options, std::string features,
                                           unsigned threads, std::span<const fs::path> sources) {
  options.validate();
  audio_conditioning_.reset();
  if (!options.enabled) return;
  if (audio.size() != tracks.size())
    throw Error(fmt::format("audio conditioning: audio for {} of {} training tracks", audio.size(), tracks.size()));
  std::vector<FeatureMatrix> paths(tracks.size());
  std::vector<std::vector<phonetics::PhoneId>> phones(tracks.size());
  std::vector<AudioConditioningSample> samples(tracks.size());
  for (std::size_t i = 0; i < tracks.size(); ++i) {
    check_track(tracks[i]);
    if (static_cast<std::size_t>(audio[i].rows()) != tracks[i].frames())
      throw Error(
          fmt::format("{} frames of audio features for a track of {} frames", audio[i].rows(), tracks[i].frames()),
          track_name(sources, i));
    phones[i] = tracks[i].phones;
    for (phonetics::PhoneId& phone : phones[i]) phone = parents_[phone];
    paths[i] = most_likely(phones[i], Generation::smooth);
    samples[i] = {&tracks[i].features, &paths[i], phones[i], &audio[i]};
  }
  audio_conditioning_ =
      std::make_shared<const AudioConditioning>(AudioConditioning::fit(samples, options, std::move(features), threads));
}

FeatureMatrix DynamicsModel::sample(std::span<const phonetics::PhoneId> phones, std::mt19937_64& rng) const {
  return draw(resolve(phones), rng);
}

std::unique_ptr<FrameStream> DynamicsModel::stream(Generation generation, std::uint64_t seed) const {
  std::unique_ptr<FrameStream> frames =
      std::make_unique<ResolvingStream>(make_stream(), parents_, backoff_lookahead(fps_));
  if (generation == Generation::plain) return frames;
  if (motion_filter_) frames = motion_filter_->wrap(std::move(frames), filter_timing(generation));
  if (adds_residual(generation) && residual_) frames = residual_->wrap(std::move(frames), seed);
  return frames;
}

void DynamicsModel::check_track(const track::Track& track) const {
  if (track.dim() != dim_)
    throw Error("track has " + std::to_string(track.dim()) + " features per frame, the model " + std::to_string(dim_));
  if (static_cast<Eigen::Index>(track.phones.size()) != track.features.rows())
    throw Error("track has a different number of phones and feature rows");
  if (track.frames() == 0) throw Error("track has no frames");
  if (!track.features.allFinite()) throw Error("track has a feature value that is not a finite number");
}

nlohmann::json DynamicsModel::to_json() const {
  nlohmann::json json;
  json["format"] = kFormat;
  json["kind"] = kind_name(kind());
  json["version"] = audio_conditioning_ ? kVersion : kVersionWithoutAudioConditioning;
  json["dim"] = dim_;
  json["fps"] = fps_.to_string();
  nlohmann::json backoff = nlohmann::json::object();
  for (std::size_t p = 0; p < phonetics::kPhoneCount; ++p)
    if (parents_[p] != p)
      backoff[std::string(phonetics::phone_name(static_cast<phonetics::PhoneId>(p)))] =
          phonetics::phone_name(parents_[p]);
  json["backoff"] = backoff;
  if (!face_model_id_.empty()) json["face_model_id"] = face_model_id_;
  if (motion_filter_) json["motion_filter"] = motion_filter_->to_json();
  if (residual_) json["residual_process"] = residual_->to_json();
  if (audio_conditioning_) json["audio_conditioning"] = audio_conditioning_->to_json();
  write_parameters(json);
  return json;
}

void DynamicsModel::from_json(const nlohmann::json& json, const fs::path& source) {
  if (!json.is_object()) throw Error("not a lipmotion dynamics model (not a JSON object)", source);
  read_choice(json, "format", {kFormat.data()}, source);
  read_choice(json, "kind", {kind_name(kind()).data()}, source);
  const auto version = json.find("version");
  if (version == json.end() || !version->is_number_integer()) throw Error("missing \"version\"", source);
  if (version->get<int>() < 1 || version->get<int>() > kVersion)
    throw Error("model file version " + std::to_string(version->get<int>()) +
                    " is not supported (this program reads versions 1 to " + std::to_string(kVersion) + ")",
                source);
  const auto dim = json.find("dim");
  if (dim == json.end() || !dim->is_number_integer() || dim->get<std::int64_t>() < 1 ||
      dim->get<std::int64_t>() > kMaxDim)
    throw Error("\"dim\" must be an integer from 1 to " + std::to_string(kMaxDim), source);
  const auto fps = json.find("fps");
  if (fps == json.end() || !fps->is_string()) throw Error("missing \"fps\"", source);
  try {
    fps_ = FrameRate::parse(fps->get<std::string>());
  } catch (const std::exception&) {
    std::throw_with_nested(Error("bad \"fps\"", source));
  }
  dim_ = dim->get<Eigen::Index>();
  face_model_id_.clear();
  if (const auto face = json.find("face_model_id"); face != json.end()) {
    if (!face->is_string() || face->get<std::string>().size() > 256) throw Error("bad \"face_model_id\"", source);
    face_model_id_ = face->get<std::string>();
  }
  for (std::size_t p = 0; p < phonetics::kPhoneCount; ++p) parents_[p] = static_cast<phonetics::PhoneId>(p);
  for (const auto& [name, parent] : require_object(json, "backoff", source).items()) {
    const auto child = phonetics::find_phone(name);
    const auto target = parent.is_string() ? phonetics::find_phone(parent.get<std::string>()) : std::nullopt;
    if (!child || *child >= phonetics::kPhoneCount || !target || *target >= phonetics::kPhoneCount)
      throw Error("bad backoff entry \"" + name + "\"", source);
    parents_[*child] = *target;
  }
  for (std::size_t p = 0; p < phonetics::kPhoneCount; ++p)
    if (parents_[parents_[p]] != parents_[p])
      throw Error("backoff of " + std::string(phonetics::phone_name(static_cast<phonetics::PhoneId>(p))) +
                      " leads to a phone that backs off itself",
                  source);
  read_parameters(json, source);
  motion_filter_.reset();
  if (const auto filter = json.find("motion_filter"); filter != json.end())
    motion_filter_ = std::make_shared<const MotionFilter>(MotionFilter::from_json(*filter, dim_, source));
  residual_.reset();
  if (const auto residual = json.find("residual_process"); residual != json.end())
    residual_ = std::make_shared<const ResidualProcess>(ResidualProcess::from_json(*residual, dim_, source));
  audio_conditioning_.reset();
  if (const auto conditioning = json.find("audio_conditioning"); conditioning != json.end())
    audio_conditioning_ =
        std::make_shared<const AudioConditioning>(AudioConditioning::from_json(*conditioning, dim_, source));
}

std::unique_ptr<DynamicsModel> make_model(ModelKind kind) {
  switch (kind) {
    case ModelKind::dpds:
      return std::make_unique<DpdsModel>();
    case ModelKind::slds:
      return std::make_unique<SldsModel>();
    case ModelKind::brand:
      return std::make_unique<BrandModel>();
    case ModelKind::hmm:
      return std::make_unique<HmmModel>();
    case ModelKind::arhmm:
      return std::make_unique<ArHmmModel>();
  }
  throw Error("unknown model kind");
}

namespace {

// JSON has no NaN or infinity (the library writes them as null): a model holding one could not be
// read back.
bool all_numbers_finite(const nlohmann::json& json) {
  if (json.is_number_float()) return std::isfinite(json.get<double>());
  if (json.is_structured())
    for (const auto& item : json)
      if (!all_numbers_finite(item)) return false;
  return true;
}

}  // namespace

void save_model(const DynamicsModel& model, const fs::path& path) {
  const nlohmann::json json = model.to_json();
  if (!all_numbers_finite(json))
    throw Error(
        "not written: the trained model has a parameter that is not a finite number (are the tracks' values "
        "far out of range?)",
        path);
  // 17 significant digits: a saved model reloads bit for bit.
  const std::string text = json.dump(1, ' ', false, nlohmann::json::error_handler_t::strict);
  write_text_atomically(path, text + "\n");
}

namespace {

// Shipped models are a few hundred kilobytes; the parsed JSON takes several times the text.
constexpr std::size_t kMaxModelFileBytes = std::size_t(256) << 20;

std::unique_ptr<DynamicsModel> parse_model_file(const fs::path& path) {
  const std::string text = read_file_at_most(path, kMaxModelFileBytes);
  nlohmann::json json;
  try {
    json = nlohmann::json::parse(text);
  } catch (const nlohmann::json::exception& e) {
    throw Error("not a lipmotion model file (invalid JSON: " + shorten(e.what()) + ")", path);
  }
  if (!json.is_object() || !json.contains("kind") || !json["kind"].is_string())
    throw Error("not a lipmotion model file (no \"kind\")", path);
  ModelKind kind;
  try {
    kind = parse_kind(json["kind"].get<std::string>());
  } catch (const UsageError& e) {
    throw Error(e.what(), path);
  }
  auto model = make_model(kind);
  model->from_json(json, path);
  return model;
}

}  // namespace

std::unique_ptr<DynamicsModel> load_model(const fs::path& path) {
  return reading(path, [&]() { return parse_model_file(path); });
}

}  // namespace lipmotion::dynamics
