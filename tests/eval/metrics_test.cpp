// The error measures and motion proxies against values worked out by hand.
#include <cmath>

#include <gtest/gtest.h>

#include "core/error.hpp"
#include "eval/metrics.hpp"

namespace lipmotion::eval {
namespace {

FeatureMatrix rows(std::initializer_list<std::initializer_list<double>> values) {
  FeatureMatrix m(static_cast<Eigen::Index>(values.size()), static_cast<Eigen::Index>(values.begin()->size()));
  Eigen::Index r = 0;
  for (const auto& row : values) {
    Eigen::Index c = 0;
    for (const double v : row) m(r, c++) = v;
    ++r;
  }
  return m;
}

// generated − real = [[0, 1], [1, 2], [0, −2]].
const FeatureMatrix kGenerated = rows({{1, 2}, {3, 5}, {4, 4}});
const FeatureMatrix kReal = rows({{1, 1}, {2, 3}, {4, 6}});

TEST(Metrics, ErrorsOverEveryFrameAndFeature) {
  TrajectoryComparison c(2);
  c.add(kGenerated, kReal);
  EXPECT_EQ(c.frames(), 3u);
  EXPECT_DOUBLE_EQ(c.l1(), 6.0 / 6.0);
  EXPECT_DOUBLE_EQ(c.rms(), std::sqrt(10.0 / 6.0));
  EXPECT_DOUBLE_EQ(c.linf(), 2.0);
}

TEST(Metrics, MotionRatiosAndCorrelations) {
  TrajectoryComparison c(2);
  c.add(kGenerated, kReal);
  // Velocities: generated (2, 3), (1, −1) → 15; real (1, 2), (2, 3) → 18.
  EXPECT_DOUBLE_EQ(c.velocity_ratio(), std::sqrt(15.0 / 18.0));
  // Accelerations: generated (−1, −4) → 17; real (1, 1) → 2.
  EXPECT_DOUBLE_EQ(c.acceleration_ratio(), std::sqrt(17.0 / 2.0));
  // Feature 0: (1, 3, 4) against (1, 2, 4): r = (13/3) / (14/3); feature 1: (2, 5, 4) against
  // (1, 3, 6): r = (39/9) / √(42/9 · 114/9).
  const Eigen::VectorXd r = c.feature_correlations();
  EXPECT_NEAR(r[0], 13.0 / 14.0, 1e-14);
  EXPECT_NEAR(r[1], 39.0 / std::sqrt(42.0 * 114.0), 1e-14);
  EXPECT_NEAR(c.correlation(), 0.5 * (r[0] + r[1]), 1e-15);

  const MetricValues v = metric_values(c, -3.5);
  EXPECT_EQ(v[static_cast<std::size_t>(Metric::log_likelihood)], -3.5);
  EXPECT_EQ(v[static_cast<std::size_t>(Metric::linf)], 2.0);
}

TEST(Metrics, SequencesPoolTheirFramesButNotTheirBoundaries) {
  // Frames 0-1 and frame 2 as two sequences: the errors and correlations are those of the
  // three frames together, but no velocity crosses from one sequence into the next.
  TrajectoryComparison pooled(2);
  pooled.add(kGenerated.topRows(2), kReal.topRows(2));
  TrajectoryComparison second(2);
  second.add(kGenerated.bottomRows(1), kReal.bottomRows(1));
  pooled.merge(second);
  EXPECT_DOUBLE_EQ(pooled.l1(), 1.0);
  EXPECT_DOUBLE_EQ(pooled.rms(), std::sqrt(10.0 / 6.0));
  EXPECT_DOUBLE_EQ(pooled.linf(), 2.0);
  EXPECT_DOUBLE_EQ(pooled.velocity_ratio(), std::sqrt(13.0 / 5.0));
  EXPECT_TRUE(std::isnan(pooled.acceleration_ratio()));  // no sequence has three frames
  EXPECT_NEAR(pooled.feature_correlations()[0], 13.0 / 14.0, 1e-14);
  EXPECT_NEAR(pooled.feature_correlations()[1], 39.0 / std::sqrt(42.0 * 114.0), 1e-14);
}

TEST(Metrics, ConstantTrajectoriesCorrelateZero) {
  // The mean face of one phone repeated (what an HMM makes of a steady phone).
  TrajectoryComparison c(2);
  c.add(rows({{0.1, 7}, {0.1, 8}, {0.1, 9}}), kReal);
  EXPECT_EQ(c.feature_correlations()[0], 0.0);
  // Feature 1: (7, 8, 9) against (1, 3, 6): r = 5 / √(2 · 114/9).
  EXPECT_NEAR(c.feature_correlations()[1], 5.0 / std::sqrt(2.0 * 114.0 / 9.0), 1e-14);
  TrajectoryComparison still(1);
  still.add(rows({{1}, {1}}), rows({{2}, {2}}));
  EXPECT_TRUE(std::isnan(still.velocity_ratio()));  // the real face does not move
  EXPECT_EQ(still.correlation(), 0.0);
}

TEST(Metrics, RejectsMismatchedShapes) {
  TrajectoryComparison c(2);
  EXPECT_THROW(c.add(kGenerated, kReal.topRows(2)), Error);
  EXPECT_THROW(c.add(rows({{1}}), rows({{1}})), Error);
  TrajectoryComparison other(3);
  EXPECT_THROW(c.merge(other), Error);
}

}  // namespace
}  // namespace lipmotion::eval
