#include "eval/discriminator.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <numeric>

#include <fmt/format.h>
#include <Eigen/Cholesky>

#include "core/error.hpp"
#include "eval/folds.hpp"

namespace lipmotion::eval {
namespace {

constexpr double kTiny = 1e-12;  // under every log: a feature that does not move stays finite

std::vector<Eigen::Index> used_features(const DiscriminatorOptions& options, Eigen::Index dim) {
  if (options.features.empty()) {
    std::vector<Eigen::Index> all(static_cast<std::size_t>(dim));
    std::iota(all.begin(), all.end(), Eigen::Index{0});
    return all;
  }
  for (const Eigen::Index k : options.features)
    if (k < 0 || k >= dim) throw UsageError(fmt::format("discriminator feature y{} does not exist", k));
  return options.features;
}

std::vector<WindowMeasure> used_measures(const DiscriminatorOptions& options) {
  if (options.measures.empty()) return {kWindowMeasures.begin(), kWindowMeasures.end()};
  return options.measures;
}

// The log power of a Hann-windowed window in the three modulation bands: its DFT bins 1 … n/2
// as two matrices (the taper folded in), made once per window length.
class ModulationBands {
 public:
  ModulationBands(Eigen::Index n, double fps) : cosines_(n / 2, n), sines_(n / 2, n), band_(n / 2), n_(n) {
    for (Eigen::Index j = 1; j <= n / 2; ++j) {
      for (Eigen::Index t = 0; t < n; ++t) {
        const double hann =
            0.5 * (1.0 - std::cos(2.0 * std::numbers::pi * static_cast<double>(t) / static_cast<double>(n)));
        const double angle = 2.0 * std::numbers::pi * static_cast<double>(j * t) / static_cast<double>(n);
        cosines_(j - 1, t) = hann * std::cos(angle);
        sines_(j - 1, t) = hann * std::sin(angle);
      }
      const double hz = static_cast<double>(j) * fps / static_cast<double>(n);
      band_[j - 1] = hz < 2.0 ? 0 : hz < 5.0 ? 1 : 2;
    }
  }
  void log_powers(const Eigen::VectorXd& signal, double* out) const {
    const Eigen::VectorXd re = cosines_ * signal, im = sines_ * signal;
    double bands[3] = {0.0, 0.0, 0.0};
    for (Eigen::Index j = 0; j < re.size(); ++j)
      bands[band_[j]] += (re[j] * re[j] + im[j] * im[j]) / static_cast<double>(n_);
    for (int b = 0; b < 3; ++b) out[b] = std::log(bands[b] + kTiny);
  }

 private:
  Eigen::MatrixXd cosines_, sines_;
  Eigen::VectorXi band_;
  Eigen::Index n_;
};

double log_rms(const Eigen::VectorXd& v) {
  return 0.5 * std::log(v.squaredNorm() / static_cast<double>(std::max<Eigen::Index>(v.size(), 1)) + kTiny);
}

// Standardises the columns by the training rows' mean and deviation.
struct Standardiser {
  explicit Standardiser(const Eigen::MatrixXd& x)
      : mean(x.colwise().mean()),
        scale(((x.rowwise() - mean).array().square().colwise().mean()).sqrt().max(1e-9).matrix()) {}
  Eigen::MatrixXd apply(const Eigen::MatrixXd& x) const {
    return ((x.rowwise() - mean).array().rowwise() / scale.array()).matrix();
  }
  Eigen::RowVectorXd mean, scale;
};

// Penalised logistic regression by Newton's method: weights (last entry the intercept, not
// penalised) maximising Σ log σ(±x'w) − ridge/2 |w|².
Eigen::VectorXd fit_logistic(const Eigen::MatrixXd& x, const Eigen::VectorXd& labels, double ridge) {
  const Eigen::Index n = x.rows(), p = x.cols() + 1;
  Eigen::MatrixXd design(n, p);
  design << x, Eigen::VectorXd::Ones(n);
  Eigen::VectorXd w = Eigen::VectorXd::Zero(p);
  Eigen::VectorXd penalty = Eigen::VectorXd::Constant(p, ridge);
  penalty[p - 1] = 0.0;
  for (int iteration = 0; iteration < 50; ++iteration) {
    const Eigen::ArrayXd probability = 1.0 / (1.0 + (-(design * w).array()).exp());
    const Eigen::VectorXd gradient =
        design.transpose() * (labels.array() - probability).matrix() - penalty.cwiseProduct(w);
    const Eigen::ArrayXd weight = (probability * (1.0 - probability)).max(1e-12);
    Eigen::MatrixXd hessian = design.transpose() * (design.array().colwise() * weight).matrix();
    hessian.diagonal() += penalty;
    hessian.diagonal().array() += 1e-9;
    const Eigen::VectorXd step = hessian.ldlt().solve(gradient);
    if (!step.allFinite()) break;
    w += step;
    if (step.cwiseAbs().maxCoeff() < 1e-8) break;
  }
  return w;
}

}  // namespace

std::string_view window_measure_name(WindowMeasure measure) {
  switch (measure) {
    case WindowMeasure::velocity:
      return "velocity";
    case WindowMeasure::acceleration:
      return "acceleration";
    case WindowMeasure::deviation:
      return "deviation";
    case WindowMeasure::band_below_2hz:
      return "band_below_2hz";
    case WindowMeasure::band_2_to_5hz:
      return "band_2_to_5hz";
    case WindowMeasure::band_above_5hz:
      return "band_above_5hz";
  }
  return "?";
}

Eigen::MatrixXd window_features(const FeatureMatrix& track, const DiscriminatorOptions& options) {
  const std::vector<Eigen::Index> used = used_features(options, track.cols());
  const std::vector<WindowMeasure> measures = used_measures(options);
  const auto frames = static_cast<std::size_t>(track.rows());
  const std::size_t count = frames < options.window ? 0 : (frames - options.window) / options.hop + 1;
  const auto per_feature = static_cast<Eigen::Index>(measures.size());
  Eigen::MatrixXd out(static_cast<Eigen::Index>(count), static_cast<Eigen::Index>(used.size()) * per_feature);
  const auto n = static_cast<Eigen::Index>(options.window);
  const ModulationBands bands(n, options.fps);
  std::array<double, kWindowMeasures.size()> all{};
  for (std::size_t w = 0; w < count; ++w) {
    const auto start = static_cast<Eigen::Index>(w * options.hop);
    for (std::size_t u = 0; u < used.size(); ++u) {
      const Eigen::VectorXd x = track.col(used[u]).segment(start, n);
      const Eigen::VectorXd velocity = x.tail(n - 1) - x.head(n - 1);
      const Eigen::VectorXd acceleration = velocity.tail(n - 2) - velocity.head(n - 2);
      all[0] = log_rms(velocity);
      all[1] = log_rms(acceleration);
      const Eigen::VectorXd centred = (x.array() - x.mean()).matrix();
      all[2] = log_rms(centred);
      bands.log_powers(centred, all.data() + 3);
      for (Eigen::Index m = 0; m < per_feature; ++m)
        out(static_cast<Eigen::Index>(w), static_cast<Eigen::Index>(u) * per_feature + m) =
            all.at(static_cast<std::size_t>(measures[static_cast<std::size_t>(m)]));
    }
  }
  return out;
}

double roc_auc(std::span<const double> positive, std::span<const double> negative) {
  if (positive.empty() || negative.empty()) throw Error("an AUC needs scores of both classes");
  const auto finite = [](std::span<const double> scores) {
    return std::all_of(scores.begin(), scores.end(), [](double s) { return std::isfinite(s); });
  };
  if (!finite(positive) || !finite(negative)) throw Error("an AUC needs finite scores");
  std::vector<std::pair<double, int>> all;
  all.reserve(positive.size() + negative.size());
  for (const double s : positive) all.emplace_back(s, 1);
  for (const double s : negative) all.emplace_back(s, 0);
  std::sort(all.begin(), all.end());
  // Rank sum of the positives with ties sharing their mean rank.
  double rank_sum = 0.0;
  for (std::size_t i = 0; i < all.size();) {
    std::size_t j = i;
    std::size_t positives = 0;
    while (j < all.size() && all[j].first == all[i].first) positives += static_cast<std::size_t>(all[j++].second);
    rank_sum += static_cast<double>(positives) * 0.5 * static_cast<double>(i + 1 + j);
    i = j;
  }
  const double p = static_cast<double>(positive.size()), q = static_cast<double>(negative.size());
  return (rank_sum - p * (p + 1.0) / 2.0) / (p * q);
}

DiscriminatorResult discriminate(std::span<const FeatureMatrix> real, std::span<const FeatureMatrix> generated,
                                 const DiscriminatorOptions& options) {
  if (real.size() != generated.size()) throw Error("the discriminator needs one generated track per real one");
  if (options.window < 3 || options.hop < 1) throw UsageError("the discriminator's window needs 3 frames or more");
  std::vector<Eigen::MatrixXd> real_windows, generated_windows;
  DiscriminatorResult result;
  for (std::size_t i = 0; i < real.size(); ++i) {
    real_windows.push_back(window_features(real[i], options));
    generated_windows.push_back(window_features(generated[i], options));
    result.windows += static_cast<std::size_t>(real_windows.back().rows() + generated_windows.back().rows());
  }
  if (result.windows == 0)
    throw Error(fmt::format("no track is {} frames long: nothing to discriminate", options.window));
  for (std::size_t i = 0; i < real.size(); ++i)
    if (!real_windows[i].allFinite() || !generated_windows[i].allFinite())
      throw Error(fmt::format("sequence {}: a track holds values whose window features are not finite", i + 1));
  const auto stack = [&](std::span<const std::size_t> sequences, const std::vector<Eigen::MatrixXd>& windows) {
    Eigen::Index rows = 0;
    for (const std::size_t i : sequences) rows += windows[i].rows();
    Eigen::MatrixXd out(rows, windows.front().cols());
    rows = 0;
    for (const std::size_t i : sequences) {
      out.middleRows(rows, windows[i].rows()) = windows[i];
      rows += windows[i].rows();
    }
    return out;
  };
  std::vector<double> aucs;
  for (const Partition& partition : k_fold_partitions(real.size(), options.folds, options.seed)) {
    const Eigen::MatrixXd train_real = stack(partition.train, real_windows);
    const Eigen::MatrixXd train_generated = stack(partition.train, generated_windows);
    const Eigen::MatrixXd test_real = stack(partition.test, real_windows);
    const Eigen::MatrixXd test_generated = stack(partition.test, generated_windows);
    if (train_real.rows() == 0 || train_generated.rows() == 0 || test_real.rows() == 0 || test_generated.rows() == 0)
      continue;
    Eigen::MatrixXd train(train_real.rows() + train_generated.rows(), train_real.cols());
    train << train_real, train_generated;
    Eigen::VectorXd labels(train.rows());
    labels << Eigen::VectorXd::Ones(train_real.rows()), Eigen::VectorXd::Zero(train_generated.rows());
    const Standardiser standardiser(train);
    const Eigen::VectorXd w = fit_logistic(standardiser.apply(train), labels, options.ridge);
    const auto scores = [&](const Eigen::MatrixXd& x) {
      const Eigen::VectorXd s = standardiser.apply(x) * w.head(w.size() - 1);
      return std::vector<double>(s.data(), s.data() + s.size());
    };
    const std::vector<double> real_scores = scores(test_real), generated_scores = scores(test_generated);
    aucs.push_back(roc_auc(real_scores, generated_scores));
  }
  if (aucs.size() < 2) throw Error("too few folds with windows of both kinds to discriminate");
  result.auc = t_interval(aucs);
  return result;
}

}  // namespace lipmotion::eval
