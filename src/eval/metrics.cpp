#include "eval/metrics.hpp"

#include <cmath>
#include <limits>

#include "core/error.hpp"

namespace lipmotion::eval {
namespace {

struct MetricText {
  std::string_view name, title, goal, definition;
};

constexpr std::array<MetricText, kMetricCount> kText = {{
    {"l1", "L1 error", "lower",
     "mean over all test frames t and features k of |yhat_tk - y_tk| (sum over the test set / (frames x d))"},
    {"rms", "RMS error", "lower", "sqrt of the mean over all test frames and features of (yhat_tk - y_tk)^2"},
    {"linf", "L-infinity error", "lower", "max over all test frames and features of |yhat_tk - y_tk|"},
    {"loglik", "Log-likelihood per frame", "higher",
     "sum over test sequences of log p(y | phones) / total test frames (natural log; brand's density is over "
     "[y, dy], twice the features, so it is not comparable with the others)"},
    {"velocity_ratio", "Velocity RMS ratio", "closer to 1",
     "sqrt(sum_t |yhat_t - yhat_{t-1}|^2 / sum_t |y_t - y_{t-1}|^2) over t >= 2 of every test sequence; "
     "below 1: the generated face moves less than the real one (over-smoothing)"},
    {"acceleration_ratio", "Acceleration RMS ratio", "closer to 1",
     "the same ratio with second differences yhat_t - 2 yhat_{t-1} + yhat_{t-2} (t >= 3)"},
    {"correlation", "Correlation", "higher",
     "Pearson correlation of yhat_k and y_k over all test frames, per feature k, averaged over the d features "
     "(0 for a feature whose generated or real values are constant)"},
}};

const MetricText& text_of(Metric metric) { return kText[static_cast<std::size_t>(metric)]; }

// Squared norm of the n-th differences of the rows (n = 1 or 2).
double difference_energy(const FeatureMatrix& x, int order) {
  const Eigen::Index rows = x.rows() - order;
  if (rows <= 0) return 0.0;
  if (order == 1) return (x.bottomRows(rows) - x.topRows(rows)).squaredNorm();
  return (x.bottomRows(rows) - 2.0 * x.middleRows(1, rows) + x.topRows(rows)).squaredNorm();
}

// A variance this small relative to the values' size is rounding in the mean of a constant.
bool varies(double moment, double mean, std::size_t n) {
  return moment > static_cast<double>(n) * 1e-24 * (mean * mean) + std::numeric_limits<double>::min();
}

}  // namespace

std::string_view metric_name(Metric metric) { return text_of(metric).name; }
std::string_view metric_title(Metric metric) { return text_of(metric).title; }
std::string_view metric_goal(Metric metric) { return text_of(metric).goal; }
std::string_view metric_definition(Metric metric) { return text_of(metric).definition; }

TrajectoryComparison::TrajectoryComparison(Eigen::Index dim)
    : dim_(dim),
      mean_generated_(Eigen::ArrayXd::Zero(dim)),
      mean_real_(Eigen::ArrayXd::Zero(dim)),
      moment_generated_(Eigen::ArrayXd::Zero(dim)),
      moment_real_(Eigen::ArrayXd::Zero(dim)),
      co_moment_(Eigen::ArrayXd::Zero(dim)) {}

void TrajectoryComparison::add(const FeatureMatrix& generated, const FeatureMatrix& real) {
  if (generated.rows() != real.rows() || generated.cols() != real.cols() || real.cols() != dim_)
    throw Error("comparison: the generated and real trajectories differ in shape");
  if (real.rows() == 0) return;
  TrajectoryComparison sequence(dim_);
  const auto difference = (generated - real).array().abs();
  sequence.frames_ = static_cast<std::size_t>(real.rows());
  sequence.sum_abs_ = difference.sum();
  sequence.sum_squares_ = difference.square().sum();
  sequence.max_abs_ = difference.maxCoeff();
  sequence.velocity_generated_ = difference_energy(generated, 1);
  sequence.velocity_real_ = difference_energy(real, 1);
  sequence.acceleration_generated_ = difference_energy(generated, 2);
  sequence.acceleration_real_ = difference_energy(real, 2);
  sequence.mean_generated_ = generated.colwise().mean().transpose().array();
  sequence.mean_real_ = real.colwise().mean().transpose().array();
  const FeatureMatrix centred_generated = generated.rowwise() - sequence.mean_generated_.matrix().transpose();
  const FeatureMatrix centred_real = real.rowwise() - sequence.mean_real_.matrix().transpose();
  sequence.moment_generated_ = centred_generated.colwise().squaredNorm().transpose().array();
  sequence.moment_real_ = centred_real.colwise().squaredNorm().transpose().array();
  sequence.co_moment_ = centred_generated.cwiseProduct(centred_real).colwise().sum().transpose().array();
  merge(sequence);
}

void TrajectoryComparison::merge(const TrajectoryComparison& other) {
  if (other.dim_ != dim_) throw Error("comparison: merging comparisons of different dimensions");
  if (other.frames_ == 0) return;
  const double na = static_cast<double>(frames_), nb = static_cast<double>(other.frames_), n = na + nb;
  const Eigen::ArrayXd delta_generated = other.mean_generated_ - mean_generated_;
  const Eigen::ArrayXd delta_real = other.mean_real_ - mean_real_;
  const double weight = na * nb / n;
  moment_generated_ += other.moment_generated_ + delta_generated.square() * weight;
  moment_real_ += other.moment_real_ + delta_real.square() * weight;
  co_moment_ += other.co_moment_ + delta_generated * delta_real * weight;
  mean_generated_ += delta_generated * (nb / n);
  mean_real_ += delta_real * (nb / n);
  frames_ += other.frames_;
  sum_abs_ += other.sum_abs_;
  sum_squares_ += other.sum_squares_;
  max_abs_ = std::max(max_abs_, other.max_abs_);
  velocity_generated_ += other.velocity_generated_;
  velocity_real_ += other.velocity_real_;
  acceleration_generated_ += other.acceleration_generated_;
  acceleration_real_ += other.acceleration_real_;
}

double TrajectoryComparison::l1() const {
  return sum_abs_ / (static_cast<double>(frames_) * static_cast<double>(dim_));
}

double TrajectoryComparison::rms() const {
  return std::sqrt(sum_squares_ / (static_cast<double>(frames_) * static_cast<double>(dim_)));
}

double TrajectoryComparison::linf() const { return max_abs_; }

double TrajectoryComparison::velocity_ratio() const {
  return velocity_real_ > 0.0 ? std::sqrt(velocity_generated_ / velocity_real_)
                              : std::numeric_limits<double>::quiet_NaN();
}

double TrajectoryComparison::acceleration_ratio() const {
  return acceleration_real_ > 0.0 ? std::sqrt(acceleration_generated_ / acceleration_real_)
                                  : std::numeric_limits<double>::quiet_NaN();
}

Eigen::VectorXd TrajectoryComparison::feature_correlations() const {
  Eigen::VectorXd r(dim_);
  for (Eigen::Index k = 0; k < dim_; ++k) {
    const bool defined =
        varies(moment_generated_[k], mean_generated_[k], frames_) && varies(moment_real_[k], mean_real_[k], frames_);
    r[k] = defined ? co_moment_[k] / std::sqrt(moment_generated_[k] * moment_real_[k]) : 0.0;
  }
  return r;
}

double TrajectoryComparison::correlation() const { return dim_ > 0 ? feature_correlations().mean() : 0.0; }

MetricValues metric_values(const TrajectoryComparison& comparison, double log_likelihood_per_frame) {
  MetricValues values{};
  values[static_cast<std::size_t>(Metric::l1)] = comparison.l1();
  values[static_cast<std::size_t>(Metric::rms)] = comparison.rms();
  values[static_cast<std::size_t>(Metric::linf)] = comparison.linf();
  values[static_cast<std::size_t>(Metric::log_likelihood)] = log_likelihood_per_frame;
  values[static_cast<std::size_t>(Metric::velocity_ratio)] = comparison.velocity_ratio();
  values[static_cast<std::size_t>(Metric::acceleration_ratio)] = comparison.acceleration_ratio();
  values[static_cast<std::size_t>(Metric::correlation)] = comparison.correlation();
  return values;
}

}  // namespace lipmotion::eval
