// The residual process against its definition (dynamics/residual_process.hpp): fitted to tracks
// that are a path plus a known AR(2) process it recovers the process, its draws have the fitted
// autocovariance from the first frame on and give the output the target velocity, a seed fixes
// the draw, a stream adds exactly what the whole sequence gets, and it round-trips through the
// model file while older files load without it.
#include <cmath>
#include <random>
#include <vector>

#include <gtest/gtest.h>

#include "core/error.hpp"
#include "dynamics/model.hpp"
#include "dynamics/motion_filter.hpp"
#include "dynamics/residual_process.hpp"
#include "synthetic.hpp"

namespace lipmotion::dynamics {
namespace {

constexpr double kA1 = 1.2, kA2 = -0.5, kSigma = 0.7;

struct Pairs {
  std::vector<FeatureMatrix> paths, real;
};

// Paths: slow sinusoids (a smooth generator); real tracks: the path plus an AR(2) process of
// coefficients (kA1, kA2) and innovation kSigma in feature 0, twice that innovation in feature 1.
Pairs make_pairs(std::uint64_t seed, int sequences = 60, Eigen::Index frames = 200) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> normal(0.0, 1.0);
  Pairs pairs;
  for (int s = 0; s < sequences; ++s) {
    FeatureMatrix x(frames, 2), y(frames, 2);
    double n1[2] = {0.0, 0.0}, n2[2] = {0.0, 0.0};
    for (Eigen::Index t = -100; t < frames; ++t) {
      for (int k = 0; k < 2; ++k) {
        const double value = kA1 * n1[k] + kA2 * n2[k] + kSigma * (1.0 + k) * normal(rng);
        n2[k] = n1[k];
        n1[k] = value;
      }
      if (t < 0) continue;
      for (int k = 0; k < 2; ++k) {
        x(t, k) = 10.0 * std::sin(0.05 * static_cast<double>(t + 13 * s) * (1.0 + k));
        y(t, k) = x(t, k) + n1[k];
      }
    }
    pairs.paths.push_back(x);
    pairs.real.push_back(y);
  }
  return pairs;
}

double velocity_variance(const std::vector<FeatureMatrix>& tracks, Eigen::Index k) {
  double sum = 0.0, count = 0.0;
  for (const FeatureMatrix& track : tracks)
    for (Eigen::Index t = 1; t < track.rows(); ++t) {
      sum += std::pow(track(t, k) - track(t - 1, k), 2);
      count += 1.0;
    }
  return sum / count;
}

TEST(ResidualProcess, RecoversAKnownAutoregressionAndItsVariance) {
  const Pairs pairs = make_pairs(1);
  const ResidualProcess process = ResidualProcess::fit(pairs.paths, pairs.real, ResidualOptions{}, 1.0);
  ASSERT_EQ(process.dim(), 2);
  ASSERT_EQ(process.order(), 2);
  for (Eigen::Index k = 0; k < 2; ++k) {
    EXPECT_NEAR(process.coefficients()(k, 0), kA1, 0.03) << k;
    EXPECT_NEAR(process.coefficients()(k, 1), kA2, 0.03) << k;
    // The real tracks move by path + process, so the process restores the whole missing velocity:
    // its own innovation.
    EXPECT_NEAR(process.innovation()[k] / (kSigma * (1.0 + static_cast<double>(k))), 1.0, 0.05) << k;
  }
}

TEST(ResidualProcess, DrawsHaveTheFittedAutocovarianceAndTheTargetVelocity) {
  const Pairs pairs = make_pairs(2);
  for (const double target : {1.0, 1.2}) {
    const ResidualProcess process = ResidualProcess::fit(pairs.paths, pairs.real, ResidualOptions{}, target);
    std::vector<FeatureMatrix> generated;
    for (std::size_t s = 0; s < pairs.paths.size(); ++s) generated.push_back(process.apply(pairs.paths[s], 100 + s));
    // E(Δŷ)² = ρ² E(Δy)² on the training paths, summed over the features.
    EXPECT_NEAR((velocity_variance(generated, 0) + velocity_variance(generated, 1)) /
                    (target * target * (velocity_variance(pairs.real, 0) + velocity_variance(pairs.real, 1))),
                1.0, 0.05)
        << "target " << target;
    for (Eigen::Index k = 0; k < 2; ++k) {
      // The added draws' autocovariance at lags 0 … 2 is the process's.
      const Eigen::VectorXd gamma = process.autocovariance(k);
      Eigen::VectorXd empirical = Eigen::VectorXd::Zero(3);
      double frames = 0.0;
      for (std::size_t s = 0; s < generated.size(); ++s) {
        const Eigen::VectorXd n = generated[s].col(k) - pairs.paths[s].col(k);
        for (int lag = 0; lag <= 2; ++lag)
          for (Eigen::Index t = lag; t < n.size(); ++t) empirical[lag] += n[t] * n[t - lag];
        frames += static_cast<double>(n.size());
      }
      empirical /= frames;
      for (int lag = 0; lag <= 2; ++lag)
        EXPECT_NEAR(empirical[lag] / gamma[0], gamma[lag] / gamma[0], 0.06) << "lag " << lag << " y" << k;
    }
  }
}

TEST(ResidualProcess, IsStationaryFromTheFirstFrame) {
  const Pairs pairs = make_pairs(3, 20);
  const ResidualProcess process = ResidualProcess::fit(pairs.paths, pairs.real, ResidualOptions{}, 1.0);
  const FeatureMatrix zero = FeatureMatrix::Zero(4, 2);
  constexpr int kDraws = 4000;
  Eigen::MatrixXd second_moment = Eigen::MatrixXd::Zero(4, 2);
  for (int draw = 0; draw < kDraws; ++draw) second_moment += process.apply(zero, draw).array().square().matrix();
  second_moment /= kDraws;
  for (Eigen::Index k = 0; k < 2; ++k)
    for (Eigen::Index t = 0; t < 4; ++t)
      EXPECT_NEAR(second_moment(t, k) / process.autocovariance(k)[0], 1.0, 0.08) << "frame " << t << " y" << k;
}

TEST(ResidualProcess, ASeedFixesTheDrawAndAPathThatMovesEnoughGetsNone) {
  const Pairs pairs = make_pairs(4, 10);
  const ResidualProcess process = ResidualProcess::fit(pairs.paths, pairs.real, ResidualOptions{}, 1.0);
  EXPECT_EQ(process.apply(pairs.paths[0], 7), process.apply(pairs.paths[0], 7));
  EXPECT_GT((process.apply(pairs.paths[0], 7) - process.apply(pairs.paths[0], 8)).cwiseAbs().maxCoeff(), 0.1);
  // Paths that already move more than the real tracks: nothing is missing, nothing is added.
  const ResidualProcess none = ResidualProcess::fit(pairs.real, pairs.paths, ResidualOptions{}, 1.0);
  EXPECT_EQ(none.innovation(), Eigen::VectorXd::Zero(2));
  EXPECT_EQ(none.apply(pairs.paths[0], 7), pairs.paths[0]);
}

TEST(ResidualProcess, EveryModelLearnsOneAndStreamsExactlyWhatItGivesOffline) {
  const std::vector<track::Track> tracks = testing::two_feature_tracks(23);
  for (const ModelKind kind : {ModelKind::dpds, ModelKind::slds, ModelKind::brand, ModelKind::hmm, ModelKind::arhmm}) {
    auto model = make_model(kind);
    FitOptions options;
    options.max_iterations = 30;
    options.residual.enabled = true;
    model->fit(tracks, options);
    ASSERT_NE(model->residual_process(), nullptr) << kind_name(kind);
    const track::Track& test = tracks.front();
    const FeatureMatrix smooth = model->most_likely(test.phones, Generation::smooth);
    const FeatureMatrix offline = model->most_likely(test.phones, Generation::motion_filtered, 5);
    EXPECT_LT((model->residual_process()->apply(smooth, 5) - offline).cwiseAbs().maxCoeff(), 1e-12) << kind_name(kind);
    EXPECT_GT((offline - smooth).cwiseAbs().maxCoeff(), 1e-6) << kind_name(kind) << ": the process adds nothing";
    const auto stream = model->stream(Generation::motion_filtered, 5);
    Eigen::Index popped = 0;
    const FeatureMatrix streamed = testing::stream_whole(*stream, test.phones, offline.rows(), offline.cols(), popped);
    ASSERT_EQ(popped, offline.rows()) << kind_name(kind);
    EXPECT_LT((streamed - offline).cwiseAbs().maxCoeff(), 1e-12) << kind_name(kind);
  }
}

TEST(ResidualProcess, SharesTheVelocityWithTheMotionFilter) {
  const std::vector<track::Track> tracks = testing::two_feature_tracks(29);
  auto model = make_model(ModelKind::dpds);
  FitOptions options;
  options.max_iterations = 30;
  options.residual.enabled = true;
  options.residual.share = 0.5;
  options.motion_filter.velocity_target = 1.0;
  model->fit(tracks, options);
  // The filter aims at √(1 − share) of the real motion, the process makes up the rest.
  std::vector<FeatureMatrix> real, smooth, full;
  for (std::size_t s = 0; s < tracks.size(); ++s) {
    real.push_back(tracks[s].features);
    smooth.push_back(model->most_likely(tracks[s].phones, Generation::smooth));
    full.push_back(model->most_likely(tracks[s].phones, Generation::motion_filtered, s));
  }
  double real_total = 0.0, smooth_total = 0.0, full_total = 0.0;
  for (Eigen::Index k = 0; k < model->dim(); ++k) {
    real_total += velocity_variance(real, k);
    smooth_total += velocity_variance(smooth, k);
    full_total += velocity_variance(full, k);
  }
  EXPECT_NEAR(smooth_total / real_total, 0.5, 0.05);
  EXPECT_NEAR(full_total / real_total, 1.0, 0.15);
}

TEST(ResidualProcess, RoundTripsThroughTheModelFileAndOlderFilesLoadWithout) {
  const std::vector<track::Track> tracks = testing::two_feature_tracks(31);
  auto model = make_model(ModelKind::dpds);
  FitOptions options;
  options.max_iterations = 30;
  options.residual.enabled = true;
  model->fit(tracks, options);
  const nlohmann::json json = model->to_json();
  EXPECT_EQ(json["version"], 3);
  auto reloaded = make_model(ModelKind::dpds);
  reloaded->from_json(json, "model.json");
  ASSERT_NE(reloaded->residual_process(), nullptr);
  EXPECT_EQ(reloaded->most_likely(tracks[1].phones), model->most_likely(tracks[1].phones));

  nlohmann::json old = json;
  old.erase("residual_process");
  old["version"] = 2;
  reloaded->from_json(old, "old.json");
  EXPECT_EQ(reloaded->residual_process(), nullptr);
  EXPECT_EQ(reloaded->most_likely(tracks[1].phones), model->most_likely(tracks[1].phones, Generation::smooth));

  for (const char* field : {"coefficients", "innovation", "order", "low"}) {
    nlohmann::json bad = json;
    bad["residual_process"][field] = "x";
    EXPECT_THROW(reloaded->from_json(bad, "bad.json"), Error) << field;
  }
  nlohmann::json explosive = json;
  explosive["residual_process"]["coefficients"][0] = {1.5, 0.2};  // a root outside the unit circle
  EXPECT_THROW(reloaded->from_json(explosive, "explosive.json"), Error);
  nlohmann::json near_unit_root = json;
  near_unit_root["residual_process"]["coefficients"][0] = {0.999999999999, 0.0};
  near_unit_root["residual_process"]["innovation"][0] = 1000.0;
  EXPECT_THROW(reloaded->from_json(near_unit_root, "near.json"), Error);
  nlohmann::json negative = json;
  negative["residual_process"]["innovation"][0] = -1.0;
  EXPECT_THROW(reloaded->from_json(negative, "negative.json"), Error);
  nlohmann::json newer = json;
  newer["version"] = 5;  // beyond what this program reads
  EXPECT_THROW(reloaded->from_json(newer, "newer.json"), Error);
}

TEST(ResidualProcess, IsLearntOnlyWhenAskedAndRejectsAbsurdOptions) {
  const std::vector<track::Track> tracks = testing::two_feature_tracks(37);
  auto model = make_model(ModelKind::hmm);
  const FitOptions options;  // the process is off by default
  model->fit(tracks, options);
  EXPECT_EQ(model->residual_process(), nullptr);
  EXPECT_EQ(model->most_likely(tracks[0].phones), model->most_likely(tracks[0].phones, Generation::smooth));
  for (const auto& [order, share] : {std::pair{0, 0.5}, std::pair{13, 0.5}, std::pair{2, 1.0}, std::pair{2, -0.1}}) {
    FitOptions bad;
    bad.residual.enabled = true;
    bad.residual.order = order;
    bad.residual.share = share;
    EXPECT_THROW(bad.validate(), UsageError) << order << " " << share;
  }
}

}  // namespace
}  // namespace lipmotion::dynamics
