// How far a generated trajectory is from the real one. The paper's measures (Figure 4): L1, RMS
// and L∞ error over all frames and features, and the test log-likelihood per frame. Beyond the
// paper (its conclusion asks for better measures; its test subjects punished over-smoothing):
// how much the generated face moves compared to the real one (velocity and acceleration RMS
// ratios: 1 is right, below 1 over-smoothed, above 1 jittery) and how well each feature follows
// the real one (Pearson correlation).
#pragma once

#include <array>
#include <cstddef>
#include <string_view>

#include <Eigen/Core>

#include "track/track.hpp"

namespace lipmotion::eval {

enum class Metric { l1, rms, linf, log_likelihood, velocity_ratio, acceleration_ratio, correlation };
inline constexpr std::size_t kMetricCount = 7;
inline constexpr std::array<Metric, kMetricCount> kMetrics = {Metric::l1,
                                                              Metric::rms,
                                                              Metric::linf,
                                                              Metric::log_likelihood,
                                                              Metric::velocity_ratio,
                                                              Metric::acceleration_ratio,
                                                              Metric::correlation};

std::string_view metric_name(Metric metric);        // "l1", "rms", "linf", "loglik", …: file and JSON key
std::string_view metric_title(Metric metric);       // "L1 error", …: for tables and plots
std::string_view metric_goal(Metric metric);        // "lower", "higher" or "closer to 1"
std::string_view metric_definition(Metric metric);  // the exact formula, for the report

using MetricValues = std::array<double, kMetricCount>;

inline double value_of(const MetricValues& values, Metric metric) { return values[static_cast<std::size_t>(metric)]; }

// Sums over the frames and features of one or more (generated, real) pairs. Sums add up across
// sequences, so a test set's figures pool all its frames: a long sequence weighs more than a
// short one, as in "error over all frames and features of the test set".
class TrajectoryComparison {
 public:
  explicit TrajectoryComparison(Eigen::Index dim = 0);

  // Adds one sequence: `generated` and `real` have the same shape (frames x dim()).
  void add(const FeatureMatrix& generated, const FeatureMatrix& real);
  void merge(const TrajectoryComparison& other);

  Eigen::Index dim() const { return dim_; }
  std::size_t frames() const { return frames_; }
  // Σ|ŷ − y| / (T·d), √(Σ(ŷ − y)² / (T·d)), max|ŷ − y|: over every frame and feature.
  double l1() const;
  double rms() const;
  double linf() const;
  // √(Σ‖Δŷ_t‖² / Σ‖Δy_t‖²) with Δy_t = y_t − y_{t−1} within each sequence (t ≥ 2); NaN when
  // the real trajectories do not move.
  double velocity_ratio() const;
  // The same with second differences y_t − 2y_{t−1} + y_{t−2} (t ≥ 3).
  double acceleration_ratio() const;
  // Pearson correlation of ŷ_k with y_k over all frames, per feature k; 0 for a feature whose
  // generated or real values do not vary (a constant carries no information about the other).
  Eigen::VectorXd feature_correlations() const;
  // Their mean over features.
  double correlation() const;

 private:
  Eigen::Index dim_ = 0;
  std::size_t frames_ = 0;
  double sum_abs_ = 0.0;
  double sum_squares_ = 0.0;
  double max_abs_ = 0.0;
  double velocity_generated_ = 0.0;  // Σ‖Δŷ‖²
  double velocity_real_ = 0.0;
  double acceleration_generated_ = 0.0;
  double acceleration_real_ = 0.0;
  // Per-feature means and centred (co-)moments, merged with Chan et al.'s pairwise formula so
  // that pooling many sequences loses no precision.
  Eigen::ArrayXd mean_generated_, mean_real_, moment_generated_, moment_real_, co_moment_;
};

// The comparison's measures, with the log-likelihood per frame given beside it.
MetricValues metric_values(const TrajectoryComparison& comparison, double log_likelihood_per_frame);

}  // namespace lipmotion::eval
