// The discriminator (eval/discriminator.hpp): its AUC on hand-made scores, and that it tells
// over-smoothed tracks from real ones but not tracks of the same process from each other, and that
// one window measure alone picks out the motion it measures.
#include <cmath>
#include <random>
#include <vector>

#include <gtest/gtest.h>

#include "core/error.hpp"
#include "eval/discriminator.hpp"

namespace lipmotion::eval {
namespace {

TEST(Discriminator, AucOfHandMadeScores) {
  EXPECT_DOUBLE_EQ(roc_auc(std::vector<double>{3, 4}, std::vector<double>{1, 2}), 1.0);
  EXPECT_DOUBLE_EQ(roc_auc(std::vector<double>{1, 2}, std::vector<double>{3, 4}), 0.0);
  EXPECT_DOUBLE_EQ(roc_auc(std::vector<double>{1, 1}, std::vector<double>{1, 1}), 0.5);
  // 1 > 0.5, 1 > 0.7, 0.6 > 0.5, 0.6 < 0.7, 0.2 < both: 3 of 6 pairs.
  EXPECT_DOUBLE_EQ(roc_auc(std::vector<double>{1.0, 0.6, 0.2}, std::vector<double>{0.5, 0.7}), 0.5);
  EXPECT_DOUBLE_EQ(roc_auc(std::vector<double>{2.0}, std::vector<double>{2.0, 1.0}), 0.75);
  EXPECT_THROW(roc_auc(std::vector<double>{}, std::vector<double>{1.0}), Error);
  EXPECT_THROW(roc_auc(std::vector<double>{std::nan("")}, std::vector<double>{1.0}), Error);
}

FeatureMatrix ar_track(std::mt19937_64& rng, Eigen::Index frames, Eigen::Index dim, double smoothing) {
  std::normal_distribution<double> normal(0.0, 1.0);
  FeatureMatrix y(frames, dim);
  Eigen::RowVectorXd state = Eigen::RowVectorXd::Zero(dim), smooth = Eigen::RowVectorXd::Zero(dim);
  for (Eigen::Index t = 0; t < frames; ++t) {
    for (Eigen::Index k = 0; k < dim; ++k) state[k] = 0.7 * state[k] + normal(rng);
    smooth = smoothing * smooth + (1.0 - smoothing) * state;
    y.row(t) = smooth;
  }
  return y;
}

TEST(Discriminator, TellsOverSmoothedTracksFromRealButNotRealFromReal) {
  std::mt19937_64 rng(1);
  std::vector<FeatureMatrix> real, same, smoothed;
  for (int i = 0; i < 40; ++i) {
    real.push_back(ar_track(rng, 75, 3, 0.0));
    same.push_back(ar_track(rng, 75, 3, 0.0));
    // As smooth, but rescaled to the real deviation: only the motion differs.
    FeatureMatrix s = ar_track(rng, 75, 3, 0.8);
    smoothed.push_back(s * 3.0);
  }
  const DiscriminatorOptions options;
  const DiscriminatorResult told = discriminate(real, smoothed, options);
  EXPECT_GT(told.auc.mean, 0.95);
  EXPECT_EQ(told.auc.n, options.folds);
  EXPECT_EQ(told.windows, 40u * 2u * 5u);  // (75 − 25) / 12 + 1 = 5 windows a track
  const DiscriminatorResult untold = discriminate(real, same, options);
  // No better than chance (cross-validated by sequence, chance can come out below 0.5).
  EXPECT_LT(untold.auc.mean, 0.62);
  EXPECT_GT(told.auc.low, 0.9);
}

TEST(Discriminator, WindowFeaturesOfAStillTrackAreFinite) {
  DiscriminatorOptions options;
  options.features = {1};
  const FeatureMatrix still = FeatureMatrix::Constant(30, 2, 4.0);
  const Eigen::MatrixXd features = window_features(still, options);
  ASSERT_EQ(features.rows(), 1);
  ASSERT_EQ(features.cols(), 6);
  EXPECT_TRUE(features.allFinite());
  EXPECT_NEAR(features(0, 0), 0.5 * std::log(1e-12), 1e-9);
  // A track that moves: each of the six features of one window is where its name says.
  FeatureMatrix ramp(30, 1);
  for (Eigen::Index t = 0; t < 30; ++t) ramp(t, 0) = 2.0 * static_cast<double>(t);
  options.features = {0};
  const Eigen::MatrixXd moving = window_features(ramp, options);
  ASSERT_EQ(moving.rows(), 1);
  EXPECT_NEAR(moving(0, 0), std::log(2.0), 1e-6);          // velocity 2 every frame
  EXPECT_NEAR(moving(0, 1), 0.5 * std::log(1e-12), 1e-6);  // no acceleration
  EXPECT_GT(moving(0, 2), std::log(10.0));                 // a deviation of about 14
  EXPECT_GT(moving(0, 3), moving(0, 5));                   // a ramp's power lies low
  options.features = {2};
  EXPECT_THROW(window_features(still, options), UsageError);
}

TEST(Discriminator, OneMeasureSaysWhichMotionGivesATrackAway) {
  std::mt19937_64 rng(3);
  std::normal_distribution<double> normal(0.0, 1.0);
  std::vector<FeatureMatrix> real, jittery;
  for (int i = 0; i < 40; ++i) {
    real.push_back(ar_track(rng, 75, 2, 0.8) * 3.0);
    // A real-like track plus frame-to-frame jitter: its high band and acceleration change, its
    // slow motion does not.
    FeatureMatrix j = ar_track(rng, 75, 2, 0.8) * 3.0;
    for (Eigen::Index t = 0; t < j.rows(); ++t)
      for (Eigen::Index k = 0; k < j.cols(); ++k) j(t, k) += 0.5 * (t % 2 == 0 ? 1.0 : -1.0) * std::abs(normal(rng));
    jittery.push_back(j);
  }
  const auto auc_of = [&](WindowMeasure measure) {
    DiscriminatorOptions options;
    options.measures = {measure};
    return discriminate(real, jittery, options).auc.mean;
  };
  EXPECT_GT(auc_of(WindowMeasure::band_above_5hz), 0.95);
  EXPECT_GT(auc_of(WindowMeasure::acceleration), 0.95);
  EXPECT_LT(auc_of(WindowMeasure::band_below_2hz), 0.65);
  DiscriminatorOptions two;
  two.features = {1};
  two.measures = {WindowMeasure::deviation, WindowMeasure::velocity};
  const Eigen::MatrixXd columns = window_features(real[0], two);
  DiscriminatorOptions six;
  six.features = {1};
  const Eigen::MatrixXd all = window_features(real[0], six);
  ASSERT_EQ(columns.cols(), 2);
  EXPECT_EQ(columns.col(0), all.col(2));  // in the order asked for
  EXPECT_EQ(columns.col(1), all.col(0));
  EXPECT_EQ(window_measure_name(WindowMeasure::band_2_to_5hz), "band_2_to_5hz");
}

TEST(Discriminator, RefusesTooLittleData) {
  std::mt19937_64 rng(2);
  std::vector<FeatureMatrix> shorts = {ar_track(rng, 10, 2, 0.0), ar_track(rng, 10, 2, 0.0)};
  EXPECT_THROW(discriminate(shorts, shorts, DiscriminatorOptions{}), Error);
  std::vector<FeatureMatrix> one = {ar_track(rng, 80, 2, 0.0)};
  EXPECT_THROW(discriminate(one, shorts, DiscriminatorOptions{}), Error);
}

}  // namespace
}  // namespace lipmotion::eval
