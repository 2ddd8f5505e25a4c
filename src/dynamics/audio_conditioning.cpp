#include "dynamics/audio_conditioning.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <string_view>

#include <fmt/format.h>
#include <Eigen/Cholesky>

#include "core/error.hpp"
#include "core/parallel.hpp"
#include "dynamics/parameters.hpp"
#include "phonetics/articulation.hpp"
#include "phonetics/phone_classes.hpp"

// The design's columns, with B = (2K + 1) × the audio features, C = kAudioPhoneClasses:
//   per class: [common block: B][class 0's block: B] … [class C − 1's block: B][class intercepts: C][1]
//   otherwise: [common block: B][1]
// A frame of class k has its stacked features z in the common block and in class k's block, a 1 in
// class k's intercept and in the last column, zeros elsewhere. The normal equations are therefore
// sums of per-class moments of z (ClassMoments), never of the sparse design itself.

namespace lipmotion::dynamics {
namespace fs = std::filesystem;
namespace {

constexpr std::array<double, 11> kLambdas = {1, 3, 10, 30, 100, 300, 1e3, 3e3, 1e4, 3e4, 1e5};
constexpr std::size_t kInnerFolds = 4;
// λ for a fit on a single sequence, which cannot be cross-validated: the middle of the grid.
constexpr double kUnvalidatedLambda = 1e3;
constexpr int kMaxContext = 25;
constexpr int kMaxSmoothing = 10;
// Wider audio features than any recipe has are refused on load (a bound on the file's matrix).
constexpr Eigen::Index kMaxAudioFeatures = 256;

Eigen::Index block_width(const AudioConditioningOptions& options, Eigen::Index audio_features) {
  return (2 * options.context + 1) * audio_features;
}

Eigen::Index design_width(const AudioConditioningOptions& options, Eigen::Index audio_features) {
  const Eigen::Index block = block_width(options, audio_features);
  return options.per_class ? block * (1 + kAudioPhoneClasses) + kAudioPhoneClasses + 1 : block + 1;
}

// The audio features of frames t − K … t + K side by side, edge frames replicated.
void stack_context(const FeatureMatrix& audio, Eigen::Index t, int context, Eigen::Ref<Eigen::RowVectorXd> z) {
  const Eigen::Index q = audio.cols();
  for (int k = -context; k <= context; ++k) {
    const Eigen::Index s = std::clamp<Eigen::Index>(t + k, 0, audio.rows() - 1);
    z.segment((k + context) * q, q) = audio.row(s);
  }
}

// Sufficient statistics of one set of frames, per class: Σ zzᵀ, Σ z, n, Σ z rᵀ, Σ r and Σ r² (r the
// target residual).
struct ClassMoments {
  Eigen::MatrixXd zz, zr;
  Eigen::VectorXd z, r;
  double n = 0.0;
};

struct Moments {
  std::vector<ClassMoments> classes;
  Eigen::VectorXd rr;

  Moments(int class_count, Eigen::Index block, Eigen::Index dim) : classes(static_cast<std::size_t>(class_count)) {
    for (ClassMoments& c : classes) {
      c.zz = Eigen::MatrixXd::Zero(block, block);
      c.zr = Eigen::MatrixXd::Zero(block, dim);
      c.z = Eigen::VectorXd::Zero(block);
      c.r = Eigen::VectorXd::Zero(dim);
    }
    rr = Eigen::VectorXd::Zero(dim);
  }
  Moments& operator+=(const Moments& o) {
    for (std::size_t c = 0; c < classes.size(); ++c) {
      classes[c].zz += o.classes[c].zz;
      classes[c].zr += o.classes[c].zr;
      classes[c].z += o.classes[c].z;
      classes[c].r += o.classes[c].r;
      classes[c].n += o.classes[c].n;
    }
    rr += o.rr;
    return *this;
  }
};

// Adds one sequence's frames to `m` (its zz only in the lower triangle: symmetrise() completes it).
void add_sequence(Moments& m, const AudioConditioningSample& s, const AudioConditioningOptions& options) {
  const Eigen::Index block = block_width(options, s.audio->cols());
  Eigen::RowVectorXd z(block), r(s.real->cols());
  for (Eigen::Index t = 0; t < s.real->rows(); ++t) {
    stack_context(*s.audio, t, options.context, z);
    r = s.real->row(t) - s.path->row(t);
    ClassMoments& c = m.classes[options.per_class ? static_cast<std::size_t>(audio_phone_class(s.phones[t])) : 0];
    c.zz.selfadjointView<Eigen::Lower>().rankUpdate(z.transpose());
    c.zr.noalias() += z.transpose() * r;
    c.z += z.transpose();
    c.r += r.transpose();
    c.n += 1.0;
    m.rr += r.transpose().cwiseAbs2();
  }
}

void symmetrise(Moments& m) {
  for (ClassMoments& c : m.classes) c.zz = c.zz.selfadjointView<Eigen::Lower>();
}

// The normal equations' XᵀX and XᵀR of the design above from the moments.
struct Normal {
  Eigen::MatrixXd xx, xr;
  Eigen::VectorXd rr;
};

Normal assemble(const Moments& m, const AudioConditioningOptions& options, Eigen::Index audio_features) {
  const auto classes = static_cast<Eigen::Index>(m.classes.size());
  const bool per_class = options.per_class;
  const Eigen::Index block = block_width(options, audio_features);
  const Eigen::Index width = design_width(options, audio_features);
  const Eigen::Index dim = m.rr.size();
  const Eigen::Index last = width - 1;
  Normal n{Eigen::MatrixXd::Zero(width, width), Eigen::MatrixXd::Zero(width, dim), m.rr};
  for (Eigen::Index c = 0; c < classes; ++c) {
    const ClassMoments& s = m.classes[static_cast<std::size_t>(c)];
    n.xx.topLeftCorner(block, block) += s.zz;
    n.xx.block(0, last, block, 1) += s.z;
    n.xx(last, last) += s.n;
    n.xr.topRows(block) += s.zr;
    n.xr.row(last) += s.r.transpose();
    if (!per_class) continue;
    const Eigen::Index own = block * (1 + c), intercept = block * (1 + classes) + c;
    n.xx.block(0, own, block, block) = s.zz;
    n.xx.block(own, own, block, block) = s.zz;
    n.xx.block(0, intercept, block, 1) = s.z;
    n.xx.block(own, intercept, block, 1) = s.z;
    n.xx.block(own, last, block, 1) = s.z;
    n.xx(intercept, intercept) = s.n;
    n.xx(intercept, last) = s.n;
    n.xr.middleRows(own, block) = s.zr;
    n.xr.row(intercept) = s.r.transpose();
  }
  n.xx.triangularView<Eigen::StrictlyLower>() = n.xx.transpose().triangularView<Eigen::StrictlyLower>();
  return n;
}

// s_j², each design column's variance over the frames (floored), 0 for the unpenalised last column.
Eigen::VectorXd column_variances(const Normal& n) {
  const Eigen::Index last = n.xx.rows() - 1;
  const double frames = std::max(n.xx(last, last), 1.0);
  Eigen::VectorXd v(n.xx.rows());
  for (Eigen::Index j = 0; j < last; ++j) {
    const double mean = n.xx(j, last) / frames;
    v[j] = std::max(n.xx(j, j) / frames - mean * mean, 1e-12);
  }
  v[last] = 0.0;
  return v;
}

Eigen::MatrixXd ridge(const Normal& n, const Eigen::VectorXd& variances, double lambda) {
  // A tiny ridge on every column (the last included) keeps empty classes' columns solvable.
  Eigen::MatrixXd a = n.xx;
  const double jitter = 1e-9 * std::max(1.0, n.xx.diagonal().maxCoeff());
  a.diagonal().array() += lambda * variances.array() + jitter;
  Eigen::LLT<Eigen::MatrixXd> llt(a);
  if (llt.info() == Eigen::Success) return llt.solve(n.xr);
  return a.ldlt().solve(n.xr);
}

// Σ_t (r_tk − x_t w_k)² per feature k, from the moments of the frames scored.
Eigen::VectorXd squared_errors(const Normal& scored, const Eigen::MatrixXd& w) {
  const Eigen::MatrixXd xxw = scored.xx * w;
  Eigen::VectorXd sse(w.cols());
  for (Eigen::Index k = 0; k < w.cols(); ++k)
    sse[k] = scored.rr[k] - 2.0 * w.col(k).dot(scored.xr.col(k)) + w.col(k).dot(xxw.col(k));
  return sse;
}

void check_sample(const AudioConditioningSample& s, std::size_t index, Eigen::Index dim, Eigen::Index audio_features) {
  const auto fail = [&](const std::string& why) {
    throw Error(fmt::format("audio conditioning: training sequence {}: {}", index + 1, why));
  };
  if (s.real == nullptr || s.path == nullptr || s.audio == nullptr) fail("no track, path or audio");
  const Eigen::Index frames = s.real->rows();
  if (frames == 0) fail("no frames");
  if (s.path->rows() != frames || s.audio->rows() != frames || static_cast<Eigen::Index>(s.phones.size()) != frames)
    fail(fmt::format("{} frames of track, {} of path, {} of audio and {} phones", frames, s.path->rows(),
                     s.audio->rows(), s.phones.size()));
  if (s.real->cols() != dim || s.path->cols() != dim) fail("a track or path of another width");
  if (s.audio->cols() != audio_features) fail("audio features of another width");
  if (!s.real->allFinite() || !s.path->allFinite() || !s.audio->allFinite()) fail("values that are not finite");
}

// Smoothing passes of [¼ ½ ¼] down the rows, edges replicated.
void smooth_rows(FeatureMatrix& x, int passes) {
  if (x.rows() < 2) return;
  FeatureMatrix previous;
  for (int pass = 0; pass < passes; ++pass) {
    previous = x;
    const Eigen::Index last = x.rows() - 1;
    for (Eigen::Index t = 0; t <= last; ++t)
      x.row(t) = 0.25 * previous.row(std::max<Eigen::Index>(t - 1, 0)) + 0.5 * previous.row(t) +
                 0.25 * previous.row(std::min<Eigen::Index>(t + 1, last));
  }
}

}  // namespace

void AudioConditioningOptions::validate() const {
  if (context < 0 || context > kMaxContext)
    throw UsageError(fmt::format("--audio-context must lie in [0, {}] frames", kMaxContext));
  if (smoothing < 0 || smoothing > kMaxSmoothing)
    throw UsageError(fmt::format("--audio-smoothing must lie in [0, {}] passes", kMaxSmoothing));
}

nlohmann::json AudioConditioningOptions::to_json() const {
  return {{"enabled", enabled}, {"context", context}, {"per_class", per_class}, {"smoothing", smoothing}};
}

int audio_phone_class(phonetics::PhoneId phone) {
  // By table: it is asked for every frame.
  static const std::array<int, phonetics::kPhoneCount> classes = [] {
    std::array<int, phonetics::kPhoneCount> table{};
    for (std::size_t p = 0; p < table.size(); ++p) {
      const auto id = static_cast<phonetics::PhoneId>(p);
      const phonetics::Articulation& a = phonetics::articulation(id);
      table[p] = phonetics::is_silence(id)                  ? 0
                 : phonetics::is_bilabial(id)               ? 1
                 : phonetics::is_labiodental(id)            ? 2
                 : phonetics::is_open_vowel(id)             ? 3
                 : !phonetics::is_consonant(a) && !a.silent ? 4
                                                            : 5;
    }
    return table;
  }();
  return phone < classes.size() ? classes[phone] : 0;
}

AudioConditioning AudioConditioning::fit(std::span<const AudioConditioningSample> samples,
                                         const AudioConditioningOptions& options, std::string features,
                                         unsigned threads) {
  options.validate();
  if (samples.empty()) throw Error("audio conditioning: no training sequences");
  const Eigen::Index dim = samples.front().real ? samples.front().real->cols() : 0;
  const Eigen::Index q = samples.front().audio ? samples.front().audio->cols() : 0;
  if (q == 0 || q > kMaxAudioFeatures) throw Error("audio conditioning: the audio features have no columns");
  for (std::size_t i = 0; i < samples.size(); ++i) check_sample(samples[i], i, dim, q);
  const Eigen::Index block = block_width(options, q);

  // Moments per inner fold of the sequences (sequence i in fold i mod 4), the folds on both cores,
  // and their total.
  const std::size_t folds = std::min(kInnerFolds, samples.size());
  std::vector<Moments> fold_moments(folds, Moments(options.per_class ? kAudioPhoneClasses : 1, block, dim));
  parallel_for(
      folds,
      [&](std::size_t f) {
        for (std::size_t i = f; i < samples.size(); i += folds) add_sequence(fold_moments[f], samples[i], options);
        symmetrise(fold_moments[f]);
      },
      threads);
  Moments total = fold_moments.front();
  for (std::size_t f = 1; f < folds; ++f) total += fold_moments[f];
  const Normal all = assemble(total, options, q);
  const Eigen::VectorXd variances = column_variances(all);

  AudioConditioning model;
  model.options_ = options;
  model.features_ = std::move(features);
  model.bounds_ =
      OutputBounds::of_tracks(samples.size(), [&](std::size_t i) -> const FeatureMatrix& { return *samples[i].real; });
  model.audio_features_ = q;
  model.lambdas_ = Eigen::VectorXd::Constant(dim, kUnvalidatedLambda);
  if (folds >= 2) {
    // Held-out squared error for every (fold, λ), on both cores.
    std::vector<Eigen::VectorXd> sse(folds * kLambdas.size());
    std::vector<Normal> held_out(folds), kept(folds);
    for (std::size_t f = 0; f < folds; ++f) {
      held_out[f] = assemble(fold_moments[f], options, q);
      kept[f] = {all.xx - held_out[f].xx, all.xr - held_out[f].xr, all.rr - held_out[f].rr};
    }
    parallel_for(
        sse.size(),
        [&](std::size_t job) {
          const std::size_t f = job / kLambdas.size(), l = job % kLambdas.size();
          sse[job] = squared_errors(held_out[f], ridge(kept[f], variances, kLambdas[l]));
        },
        threads);
    for (Eigen::Index k = 0; k < dim; ++k) {
      double best = std::numeric_limits<double>::infinity();
      for (std::size_t l = 0; l < kLambdas.size(); ++l) {
        double error = 0.0;
        for (std::size_t f = 0; f < folds; ++f) error += sse[f * kLambdas.size() + l][k];
        if (error < best) {
          best = error;
          model.lambdas_[k] = kLambdas[l];
        }
      }
    }
  }
  // The weights on all sequences, one solve per λ chosen.
  model.weights_.resize(all.xx.rows(), dim);
  std::vector<double> chosen(model.lambdas_.data(), model.lambdas_.data() + dim);
  std::sort(chosen.begin(), chosen.end());
  chosen.erase(std::unique(chosen.begin(), chosen.end()), chosen.end());
  std::vector<Eigen::MatrixXd> solutions(chosen.size());
  parallel_for(
      chosen.size(), [&](std::size_t j) { solutions[j] = ridge(all, variances, chosen[j]); }, threads);
  for (Eigen::Index k = 0; k < dim; ++k) {
    const auto j =
        static_cast<std::size_t>(std::lower_bound(chosen.begin(), chosen.end(), model.lambdas_[k]) - chosen.begin());
    model.weights_.col(k) = solutions[j].col(k);
  }
  if (!model.weights_.allFinite()) throw Error("audio conditioning: the regression has no finite solution");
  return model;
}

FeatureMatrix AudioConditioning::correction(const FeatureMatrix& audio,
                                            std::span<const phonetics::PhoneId> phones) const {
  const Eigen::Index frames = audio.rows();
  if (static_cast<Eigen::Index>(phones.size()) != frames)
    throw Error(
        fmt::format("audio conditioning: {} frames of audio features for {} frames of phones", frames, phones.size()));
  if (audio.cols() != audio_features_)
    throw Error(fmt::format("audio conditioning: {} audio features a frame, the model was fitted on {}", audio.cols(),
                            audio_features_));
  const Eigen::Index block = block_width(options_, audio_features_);
  const Eigen::Index last = weights_.rows() - 1;
  const int classes = options_.per_class ? kAudioPhoneClasses : 1;
  // Per class: the common and the class's own weights summed, and the intercepts.
  std::vector<Eigen::MatrixXd> combined(static_cast<std::size_t>(classes), weights_.topRows(block));
  std::vector<Eigen::RowVectorXd> offsets(static_cast<std::size_t>(classes), weights_.row(last));
  if (options_.per_class)
    for (int c = 0; c < classes; ++c) {
      combined[static_cast<std::size_t>(c)] += weights_.middleRows(block * (1 + c), block);
      offsets[static_cast<std::size_t>(c)] += weights_.row(block * (1 + classes) + c);
    }
  FeatureMatrix out(frames, dim());
  Eigen::RowVectorXd z(block);
  for (Eigen::Index t = 0; t < frames; ++t) {
    stack_context(audio, t, options_.context, z);
    const auto c = static_cast<std::size_t>(options_.per_class ? audio_phone_class(phones[t]) : 0);
    out.row(t).noalias() = z * combined[c];
    out.row(t) += offsets[c];
  }
  smooth_rows(out, options_.smoothing);
  return out;
}

void AudioConditioning::correct(FeatureMatrix& path, const FeatureMatrix& audio,
                                std::span<const phonetics::PhoneId> phones) const {
  if (path.cols() != dim() || path.rows() != audio.rows())
    throw Error(fmt::format("audio conditioning: a path of {} x {} for {} frames of audio and {} features", path.rows(),
                            path.cols(), audio.rows(), dim()));
  const FeatureMatrix c = correction(audio, phones);
  for (Eigen::Index t = 0; t < path.rows(); ++t)
    for (Eigen::Index k = 0; k < path.cols(); ++k) {
      const double value = path(t, k);
      path(t, k) = std::clamp(value + c(t, k), std::min(bounds_.low[k], value), std::max(bounds_.high[k], value));
    }
}

nlohmann::json AudioConditioning::to_json() const {
  nlohmann::json json;
  json["version"] = kAudioConditioningVersion;
  json["features"] = features_;
  json["audio_features"] = audio_features_;
  json["context"] = options_.context;
  json["per_class"] = options_.per_class;
  json["smoothing"] = options_.smoothing;
  bounds_.write(json);
  json["lambdas"] = vector_to_json(lambdas_);
  json["weights"] = matrix_to_json(weights_);
  return json;
}

AudioConditioning AudioConditioning::from_json(const nlohmann::json& json, Eigen::Index dim, const fs::path& source) {
  if (!json.is_object()) throw Error("\"audio_conditioning\" is not an object", source);
  const auto integer = [&](const char* key, std::int64_t low, std::int64_t high) {
    const auto it = json.find(key);
    if (it == json.end() || !it->is_number_integer() || it->get<std::int64_t>() < low || it->get<std::int64_t>() > high)
      throw Error(fmt::format("\"audio_conditioning\": \"{}\" must be a whole number in [{}, {}]", key, low, high),
                  source);
    return it->get<std::int64_t>();
  };
  const std::int64_t version = integer("version", 1, kAudioConditioningVersion);
  AudioConditioning model;
  const auto features = json.find("features");
  if (features == json.end() || !features->is_string() || features->get<std::string>().size() > 200)
    throw Error("\"audio_conditioning\": \"features\" must name the audio features' recipe", source);
  model.features_ = features->get<std::string>();
  model.audio_features_ = static_cast<Eigen::Index>(integer("audio_features", 1, kMaxAudioFeatures));
  model.options_.context = static_cast<int>(integer("context", 0, kMaxContext));
  model.options_.smoothing = static_cast<int>(integer("smoothing", 0, kMaxSmoothing));
  model.options_.per_class = read_bool(json, "per_class", source);
  if (version == 1) {
    model.bounds_ = {Eigen::RowVectorXd::Constant(dim, -std::numeric_limits<double>::infinity()),
                     Eigen::RowVectorXd::Constant(dim, std::numeric_limits<double>::infinity())};
  } else {
    model.bounds_ = OutputBounds::read(json, dim, "audio_conditioning", source);
  }
  model.lambdas_ = vector_from_json(json.value("lambdas", nlohmann::json()), dim, "audio_conditioning lambdas", source,
                                    /*positive=*/true);
  model.weights_ =
      matrix_from_json(json.value("weights", nlohmann::json()), design_width(model.options_, model.audio_features_),
                       dim, "audio_conditioning weights", source);
  return model;
}

}  // namespace lipmotion::dynamics
