#include "dynamics/tasks.hpp"

#include <istream>
#include <ostream>
#include <span>
#include <string>

#include <fmt/format.h>

#include "core/atomic_file.hpp"
#include "core/error.hpp"
#include "core/limits.hpp"
#include "core/log.hpp"
#include "core/text.hpp"
#include "dynamics/brand.hpp"
#include "dynamics/live_frames.hpp"
#include "phonetics/frame_labels.hpp"
#include "phonetics/label_io.hpp"
#include "track/track_io.hpp"

namespace lipmotion::dynamics {
namespace fs = std::filesystem;
namespace {

void warn_if_other_rate(const DynamicsModel& model, const FrameRate& fps, const fs::path& model_path) {
  if (!(model.fps() == fps) && model.kind() != ModelKind::hmm)
    warn("{}: the model was trained at {} fps; at {} fps its dynamics run at a different speed", model_path.string(),
         model.fps().to_string(), fps.to_string());
}

// The face model every track was made with, or empty when any track does not say; Error when
// two say different ones (their parameters mean different faces).
std::string common_face_model_id(std::span<const track::Track> tracks, std::span<const fs::path> files) {
  std::string id;
  std::size_t first = 0;
  for (std::size_t i = 0; i < tracks.size(); ++i) {
    const std::string* own = tracks[i].find_metadata("face_model_id");
    if (own == nullptr) return {};
    if (id.empty()) {
      id = *own;
      first = i;
    } else if (*own != id) {
      throw Error(fmt::format("tracked with another face model ({}) than {} ({}): train on tracks of one face model",
                              *own, files[first].filename().string(), id),
                  files[i]);
    }
  }
  return id;
}

}  // namespace

void check_audio_recipe(const DynamicsModel& model, const std::string& recipe, const fs::path& model_file) {
  const AudioConditioning* conditioning = model.audio_conditioning();
  if (conditioning != nullptr && conditioning->feature_recipe() != recipe)
    throw Error(fmt::format("the model's audio conditioning was learnt on audio features '{}', this program computes "
                            "'{}': retrain it",
                            shorten(conditioning->feature_recipe()), recipe),
                model_file);
}

void TrainOptions::validate() const {
  fit.validate();
  if (inputs.empty()) throw UsageError("no training tracks given");
  if (output.empty()) throw UsageError("no output model file given (-o)");
  if (fit.full_transition && kind != ModelKind::arhmm && kind != ModelKind::dpds)
    throw UsageError("--full-transition is available for dpds and arhmm only");
  if (fit.full_covariance && kind != ModelKind::brand)
    throw UsageError("--full-covariance is available for brand only");
  if (fit.per_phone_output_noise && kind != ModelKind::dpds && kind != ModelKind::slds)
    throw UsageError("output noise options apply to dpds and slds only");
}

void train_model(const TrainOptions& options) {
  options.validate();
  const std::vector<fs::path> files = track::expand_track_paths(options.inputs);
  if (files.empty()) throw Error("no *.track.csv files in the given folders");
  ensure_not_an_input(options.output, files);
  const std::vector<track::Track> tracks = track::read_tracks(files, options.fps);
  auto model = make_model(options.kind);
  model->fit(tracks, options.fit, files);
  model->set_face_model_id(common_face_model_id(tracks, files));
  if (options.audio && options.fit.audio.enabled) {
    std::vector<FeatureMatrix> audio;
    audio.reserve(tracks.size());
    for (std::size_t i = 0; i < tracks.size(); ++i) audio.push_back(options.audio->features(files[i], tracks[i]));
    model->fit_audio_conditioning(tracks, audio, options.fit.audio, options.audio->recipe, options.fit.threads, files);
    info("{}: audio conditioning learnt from the {} tracks' recordings", kind_name(options.kind), tracks.size());
  }
  save_model(*model, options.output);
  std::size_t frames = 0;
  for (const track::Track& track : tracks) frames += track.frames();
  info("{} model of {} features trained on {} tracks ({} frames)", kind_name(options.kind), model->dim(), tracks.size(),
       frames);
}

void GenerateOptions::validate() const {
  const int sources = (labels ? 1 : 0) + (alignment ? 1 : 0) + (track ? 1 : 0);
  if (sources != 1) throw UsageError("give exactly one of --labels, --alignment or --track");
  if (!track && !fps) throw UsageError("--fps is required with --labels and --alignment");
  if (seed && !sample && !adds_residual(generation))
    throw UsageError("--seed needs --sample or the residual process (not with --plain or --no-residual)");
  if (output.empty()) throw UsageError("no output track given (-o)");
  if (audio && sample) throw UsageError("--audio conditions the most likely path, not a draw (--sample)");
  check_max_duration_option(max_duration);
}

void generate_track(const GenerateOptions& options) {
  options.validate();
  const fs::path input = options.labels ? *options.labels : options.alignment ? *options.alignment : *options.track;
  ensure_not_an_input(options.output, {options.model, input});
  const auto model = load_model(options.model);
  track::Track out;
  if (options.track) {
    track::Track labels = track::read_track(input, options.fps);
    check_duration(labels.fps.frame_time(static_cast<std::int64_t>(labels.frames())), options.max_duration, input);
    out.fps = labels.fps;
    out.phones = std::move(labels.phones);
  } else {
    out.fps = *options.fps;
    const phonetics::Alignment alignment = phonetics::read_alignment(input);
    check_duration(alignment.duration, options.max_duration, input);
    out.phones = phonetics::label_frames(alignment, out.fps);
  }
  if (out.phones.empty()) throw Error("no frames to generate", input);
  for (std::size_t t = 0; t < out.phones.size(); ++t)
    if (out.phones[t] == phonetics::kNoPhone)
      throw Error(fmt::format("frame {} (t = {:.3f} s) has no phone (the labels have a gap there)", t,
                              out.fps.frame_time(static_cast<std::int64_t>(t))),
                  input);
  warn_if_other_rate(*model, out.fps, options.model);
  const bool conditioned =
      !options.sample && options.audio && model->audio_conditioning() && adds_audio_conditioning(options.generation);
  if (options.audio && !model->audio_conditioning())
    warn("{}: the model has no audio conditioning (trained without the tracks' audio): --audio changes nothing",
         options.model.string());
  if (options.sample) {
    std::mt19937_64 rng(options.seed.value_or(0));
    out.features = model->sample(out.phones, rng);
  } else {
    if (conditioned) check_audio_recipe(*model, options.audio->recipe, options.model);
    const std::optional<FeatureMatrix> audio =
        conditioned ? std::optional<FeatureMatrix>(options.audio->features(out.fps, out.phones.size())) : std::nullopt;
    out.features = model->most_likely(out.phones, options.generation, options.seed.value_or(kDefaultResidualSeed),
                                      audio ? &*audio : nullptr);
  }
  out.metadata = {
      {"model", options.model.string()}, {"kind", std::string(kind_name(model->kind()))}, {"labels", input.string()}};
  if (!model->face_model_id().empty()) out.metadata.emplace_back("face_model_id", model->face_model_id());
  if (conditioned) out.metadata.emplace_back("audio_conditioned", "yes");
  if (options.sample)
    out.metadata.emplace_back("seed", std::to_string(options.seed.value_or(0)));
  else if (adds_residual(options.generation) && model->residual_process())
    out.metadata.emplace_back("residual_seed", std::to_string(options.seed.value_or(kDefaultResidualSeed)));
  track::write_track(options.output, out);
}

void StreamOptions::validate() const {
  if (lookahead && *lookahead > 100000) throw UsageError("--lookahead must be at most 100000 frames");
  check_max_duration_option(max_duration);
}

void stream_track(const StreamOptions& options, std::istream& in, std::ostream& out) {
  options.validate();
  const auto model = load_model(options.model);
  if (options.lookahead) {
    auto* brand = dynamic_cast<BrandModel*>(model.get());
    if (brand == nullptr) throw UsageError("--lookahead applies to brand models only (the others need none)");
    brand->set_stream_lookahead(*options.lookahead);
  }
  warn_if_other_rate(*model, options.fps, options.model);
  track::TrackMetadata metadata{{"model", options.model.string()}};
  if (!model->face_model_id().empty()) metadata.emplace_back("face_model_id", model->face_model_id());
  track::TrackWriter writer(out, options.fps, model->dim(), metadata);
  out.flush();
  LiveFrames frames(*model, options.fps, options.generation);
  Eigen::VectorXd frame(model->dim());
  phonetics::PhoneId phone = phonetics::kNoPhone;
  const auto write_ready = [&]() {
    while (frames.pop(phone, frame.data())) {
      writer.write(writer.frames_written(), phone, frame.data());
      if (options.on_frame) options.on_frame(phone, frame);
      out.flush();
    }
  };
  std::string line;
  std::size_t number = 0;
  while (read_bounded_line(in, line, "stdin")) {
    ++number;
    const std::string_view text = trim(line);
    if (text.empty() || text.front() == '#') continue;
    const auto fields = split_whitespace(text);
    const auto start = fields.size() == 3 ? parse_number(fields[0]) : std::nullopt;
    const auto end = fields.size() == 3 ? parse_number(fields[1]) : std::nullopt;
    const auto label = fields.size() == 3 ? phonetics::find_phone(fields[2]) : std::nullopt;
    if (!start || !end || !label || *label == phonetics::kNoPhone)
      throw Error(
          fmt::format("stdin line {}: expected 'START END PHONE' (seconds, a phone of the 41-phone set), got '{}'",
                      number, shorten(text)));
    if (*end > options.max_duration)
      throw Error(
          fmt::format("stdin line {}: ends at {} s, beyond the {:.0f} s allowed (--max-duration raises the limit)",
                      number, *end, options.max_duration));
    try {
      frames.add(phonetics::PhoneInterval{*label, *start, *end});
    } catch (const Error& e) {
      throw Error(fmt::format("stdin line {}: {}", number, e.what()));
    }
    write_ready();
  }
  if (in.bad()) throw Error("stdin: read failed");
  frames.finish();
  write_ready();
  if (!out) throw Error("stdout: write failed");
}

}  // namespace lipmotion::dynamics
