#include "dynamics/residual_process.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <string>

#include <Eigen/Cholesky>
#include <Eigen/LU>

#include "core/error.hpp"
#include "dynamics/parameters.hpp"

namespace lipmotion::dynamics {
namespace fs = std::filesystem;
namespace {

constexpr int kMaxOrder = 12;
constexpr double kTinyVariance = 1e-12;

// Autocovariances at lags 0 … order of one feature's residuals within the sequences, each
// around its own sequence's mean: a sequence's mean residual is an offset for the whole clip
// (the model's mean face against that clip's), not motion, and adding it would only add error.
Eigen::VectorXd pooled_autocovariance(std::span<const FeatureMatrix> paths, std::span<const FeatureMatrix> real,
                                      Eigen::Index k, int order) {
  Eigen::VectorXd c = Eigen::VectorXd::Zero(order + 1);
  double frames = 0.0;
  for (std::size_t s = 0; s < real.size(); ++s) {
    Eigen::VectorXd r = real[s].col(k) - paths[s].col(k);
    r.array() -= r.mean();
    for (int lag = 0; lag <= order; ++lag)
      for (Eigen::Index t = lag; t < r.size(); ++t) c[lag] += r[t] * r[t - lag];
    frames += static_cast<double>(r.size());
  }
  return c / frames;
}

// Levinson–Durbin: the AR coefficients of the Yule–Walker equations of autocovariances c, and
// the innovation variance. Every reflection coefficient has |κ| < 1 when c is positive definite,
// so the process is stationary; a lag whose κ would reach 1 ends the recursion there.
std::pair<Eigen::VectorXd, double> levinson_durbin(const Eigen::VectorXd& c) {
  const int order = static_cast<int>(c.size()) - 1;
  Eigen::VectorXd a = Eigen::VectorXd::Zero(order);
  double error = c[0];
  for (int m = 1; m <= order; ++m) {
    double acc = c[m];
    for (int j = 1; j < m; ++j) acc -= a[j - 1] * c[m - j];
    const double kappa = acc / error;
    if (!(std::abs(kappa) < 1.0 - 1e-9)) break;
    Eigen::VectorXd next = a;
    next[m - 1] = kappa;
    for (int j = 1; j < m; ++j) next[j - 1] = a[j - 1] - kappa * a[m - j - 1];
    a = next;
    error *= 1.0 - kappa * kappa;
  }
  return {a, error};
}

// True when every reflection coefficient of the AR polynomial (the step-down recursion) has
// |κ| < 1: the process is stationary.
bool stationary(Eigen::VectorXd a) {
  for (Eigen::Index m = a.size(); m >= 1; --m) {
    const double kappa = a[m - 1];
    if (!(std::abs(kappa) < 1.0)) return false;
    Eigen::VectorXd lower(m - 1);
    for (Eigen::Index j = 1; j < m; ++j) lower[j - 1] = (a[j - 1] + kappa * a[m - j - 1]) / (1.0 - kappa * kappa);
    a = lower;
  }
  return true;
}

// Velocity variance per frame of one feature, within sequences.
double velocity_variance(std::span<const FeatureMatrix> tracks, Eigen::Index k) {
  double sum = 0.0, count = 0.0;
  for (const FeatureMatrix& track : tracks)
    for (Eigen::Index t = 1; t < track.rows(); ++t) {
      const double v = track(t, k) - track(t - 1, k);
      sum += v * v;
      count += 1.0;
    }
  return count > 0.0 ? sum / count : 0.0;
}

}  // namespace

void ResidualOptions::validate() const {
  if (order < 1 || order > kMaxOrder) throw UsageError("--residual-order must lie in [1, 12]");
  if (!(share >= 0.0 && share < 1.0)) throw UsageError("--residual-share must lie in [0, 1)");
}

ResidualProcess ResidualProcess::fit(std::span<const FeatureMatrix> paths, std::span<const FeatureMatrix> real,
                                     const ResidualOptions& options, double velocity_target) {
  options.validate();
  if (paths.empty() || paths.size() != real.size()) throw Error("residual process: no pairs of paths and tracks");
  const Eigen::Index d = real.front().cols();
  ResidualProcess process;
  process.coefficients_ = Eigen::MatrixXd::Zero(d, options.order);
  process.innovation_ = Eigen::VectorXd::Zero(d);
  for (std::size_t s = 0; s < real.size(); ++s) {
    if (paths[s].rows() != real[s].rows() || paths[s].cols() != d || real[s].cols() != d)
      throw Error("residual process: a path and its track differ in shape");
  }
  process.bounds_ =
      OutputBounds::of_tracks(real.size(), [&](std::size_t s) -> const FeatureMatrix& { return real[s]; });
  // Per feature the residuals' own process; then one gain for all features.
  double real_velocity = 0.0, path_velocity = 0.0, noise_velocity = 0.0;
  for (Eigen::Index k = 0; k < d; ++k) {
    real_velocity += velocity_variance(real, k);
    path_velocity += velocity_variance(paths, k);
    const Eigen::VectorXd c = pooled_autocovariance(paths, real, k, options.order);
    if (!(c[0] > kTinyVariance)) continue;
    const auto [a, innovation_variance] = levinson_durbin(c);
    process.coefficients_.row(k) = a.transpose();
    process.innovation_[k] = std::sqrt(std::max(innovation_variance, 0.0));
    // The fitted process reproduces c at lags 0 and 1, so its velocity variance is 2(c0 − c1).
    noise_velocity += 2.0 * (c[0] - c[1]);
  }
  const double missing = velocity_target * velocity_target * real_velocity - path_velocity;
  const double gain = missing > 0.0 && noise_velocity > kTinyVariance ? std::sqrt(missing / noise_velocity) : 0.0;
  process.innovation_ *= gain;
  if (gain == 0.0) process.coefficients_.setZero();
  process.prepare_start();
  return process;
}

Eigen::VectorXd ResidualProcess::autocovariance(Eigen::Index k) const {
  // γ_l − Σ_j a_j γ_|l−j| = σ² [l = 0], l = 0 … p: p + 1 linear equations in γ_0 … γ_p.
  const int p = order();
  Eigen::MatrixXd system = Eigen::MatrixXd::Identity(p + 1, p + 1);
  for (int l = 0; l <= p; ++l)
    for (int j = 1; j <= p; ++j) system(l, std::abs(l - j)) -= coefficients_(k, j - 1);
  Eigen::VectorXd rhs = Eigen::VectorXd::Zero(p + 1);
  rhs[0] = innovation_[k] * innovation_[k];
  return system.partialPivLu().solve(rhs);
}

void ResidualProcess::prepare_start() {
  const int p = order();
  start_.assign(static_cast<std::size_t>(dim()), Eigen::MatrixXd::Zero(p, p));
  for (Eigen::Index k = 0; k < dim(); ++k) {
    if (innovation_[k] == 0.0) continue;
    const Eigen::VectorXd gamma = autocovariance(k);
    Eigen::MatrixXd covariance(p, p);
    for (int i = 0; i < p; ++i)
      for (int j = 0; j < p; ++j) covariance(i, j) = gamma[std::abs(i - j)];
    start_[static_cast<std::size_t>(k)] = covariance.llt().matrixL();
  }
}

// The process's draws, frame by frame: at frame 0 the first `order` values of every feature come
// jointly from the stationary distribution, later frames from the recursion.
class ResidualDraws {
 public:
  ResidualDraws(const ResidualProcess& process, std::uint64_t seed)
      : process_(process),
        rng_(seed),
        history_(static_cast<std::size_t>(process.dim() * process.order()), 0.0),
        start_(static_cast<std::size_t>(process.dim() * process.order()), 0.0) {}

  // Adds the next frame's values to `frame` (dim values), keeping it within the bounds.
  void add_to(double* frame) {
    const Eigen::Index d = process_.dim();
    const int p = process_.order();
    if (frame_ == 0) draw_start();
    for (Eigen::Index k = 0; k < d; ++k) {
      double* past = history_.data() + k * p;  // past[j − 1] = n_{t−j}
      double value;
      if (frame_ < p) {
        value = start_[static_cast<std::size_t>(k * p + frame_)];
      } else {
        value = process_.innovation_[k] * normal();
        for (int j = 0; j < p; ++j) value += process_.coefficients_(k, j) * past[j];
      }
      for (int j = p - 1; j > 0; --j) past[j] = past[j - 1];
      past[0] = value;
      frame[k] = std::clamp(frame[k] + value, process_.bounds_.low[k], process_.bounds_.high[k]);
    }
    ++frame_;
  }

 private:
  void draw_start() {
    const int p = process_.order();
    Eigen::VectorXd z(p);
    for (Eigen::Index k = 0; k < process_.dim(); ++k) {
      for (int i = 0; i < p; ++i) z[i] = normal();
      // Oldest first: the start holds n_0 … n_{p−1} with the stationary covariance.
      const Eigen::VectorXd values = process_.start_[static_cast<std::size_t>(k)] * z;
      for (int i = 0; i < p; ++i) start_[static_cast<std::size_t>(k * p + i)] = values[i];
    }
  }
  // A standard normal by Box–Muller from two 53-bit uniforms (portable, unlike
  // std::normal_distribution).
  double normal() {
    if (spare_) {
      spare_ = false;
      return spare_value_;
    }
    const double u1 = (static_cast<double>(rng_() >> 11) + 1.0) * 0x1.0p-53;  // (0, 1]
    const double u2 = static_cast<double>(rng_() >> 11) * 0x1.0p-53;
    const double radius = std::sqrt(-2.0 * std::log(u1));
    spare_value_ = radius * std::sin(2.0 * std::numbers::pi * u2);
    spare_ = true;
    return radius * std::cos(2.0 * std::numbers::pi * u2);
  }

  const ResidualProcess& process_;
  std::mt19937_64 rng_;
  std::vector<double> history_, start_;
  Eigen::Index frame_ = 0;
  bool spare_ = false;
  double spare_value_ = 0.0;
};

FeatureMatrix ResidualProcess::apply(const FeatureMatrix& path, std::uint64_t seed) const {
  if (path.cols() != dim()) throw Error("residual process: the path has another dimension");
  FeatureMatrix out = path;
  ResidualDraws draws(*this, seed);
  for (Eigen::Index t = 0; t < out.rows(); ++t) draws.add_to(out.row(t).data());
  return out;
}

namespace {

class ResidualStream final : public FrameStream {
 public:
  ResidualStream(const ResidualProcess& process, std::unique_ptr<FrameStream> inner, std::uint64_t seed)
      : inner_(std::move(inner)), draws_(process, seed) {}
  void push(phonetics::PhoneId phone) override { inner_->push(phone); }
  void finish() override { inner_->finish(); }
  bool pop(double* out) override {
    if (!inner_->pop(out)) return false;
    draws_.add_to(out);
    return true;
  }
  std::size_t latency() const override { return inner_->latency(); }

 private:
  std::unique_ptr<FrameStream> inner_;
  ResidualDraws draws_;
};

}  // namespace

std::unique_ptr<FrameStream> ResidualProcess::wrap(std::unique_ptr<FrameStream> inner, std::uint64_t seed) const {
  return std::make_unique<ResidualStream>(*this, std::move(inner), seed);
}

nlohmann::json ResidualProcess::to_json() const {
  nlohmann::json json;
  json["order"] = order();
  bounds_.write(json);
  json["coefficients"] = matrix_to_json(coefficients_);
  json["innovation"] = vector_to_json(innovation_);
  return json;
}

ResidualProcess ResidualProcess::from_json(const nlohmann::json& json, Eigen::Index dim, const fs::path& source) {
  if (!json.is_object()) throw Error("\"residual_process\" is not an object", source);
  const auto order = json.find("order");
  if (order == json.end() || !order->is_number_integer() || order->get<std::int64_t>() < 1 ||
      order->get<std::int64_t>() > kMaxOrder)
    throw Error("\"residual_process\": \"order\" must be an integer in [1, 12]", source);
  const int p = order->get<int>();
  ResidualProcess process;
  process.bounds_ = OutputBounds::read(json, dim, "residual_process", source);
  process.coefficients_ =
      matrix_from_json(json.value("coefficients", nlohmann::json()), dim, p, "residual_process coefficients", source);
  process.innovation_ =
      vector_from_json(json.value("innovation", nlohmann::json()), dim, "residual_process innovation", source);
  for (Eigen::Index k = 0; k < dim; ++k) {
    if (!(process.innovation_[k] >= 0.0) || process.innovation_[k] > 1e6)
      throw Error("\"residual_process\": innovation of y" + std::to_string(k) + " must lie in [0, 1e6]", source);
    if (!stationary(process.coefficients_.row(k).transpose()))
      throw Error("\"residual_process\": the process of y" + std::to_string(k) + " is not stationary", source);
  }
  process.prepare_start();
  // A process all but on the unit circle has a stationary variance no track has: refused.
  for (Eigen::Index k = 0; k < dim; ++k) {
    const double variance = process.autocovariance(k)[0];
    if (!process.start_[static_cast<std::size_t>(k)].allFinite() || !(variance >= 0.0 && variance <= 1e12))
      throw Error("\"residual_process\": the process of y" + std::to_string(k) + " has no usable stationary variance",
                  source);
  }
  return process;
}

}  // namespace lipmotion::dynamics
