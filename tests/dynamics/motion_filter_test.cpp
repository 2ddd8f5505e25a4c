// The motion filter against its definition (dynamics/motion_filter.hpp): on its training pairs it
// moves exactly as fast as the real tracks and accelerates at most as much (exactly, where the
// bound binds), strays from the mean at least as far as its variance target (exactly, where that
// bound binds), no other filter of the same taps that meets them has a smaller squared error, it streams exactly what
// it gives offline, and it round-trips through the model file. Live, frame t is the offline filter's frame t of the
// path cut at t (its future inputs the newest frame), within the filter's bounds, streamed with no latency of its own.
#include <algorithm>
#include <cmath>
#include <functional>
#include <random>
#include <span>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "core/error.hpp"
#include "dynamics/model.hpp"
#include "dynamics/motion_filter.hpp"
#include "phonetics/phone_set.hpp"
#include "support/test_support.hpp"
#include "synthetic.hpp"

namespace lipmotion::dynamics {
namespace {

// Real tracks: smoothed noise with some fast motion; paths: the same blurred further (an
// over-smoothed generator), or with extra jitter (a generator that moves too much).
struct Pairs {
  std::vector<FeatureMatrix> paths, real;
};

FeatureMatrix blur(const FeatureMatrix& y, int radius) {
  FeatureMatrix out(y.rows(), y.cols());
  for (Eigen::Index t = 0; t < y.rows(); ++t) {
    Eigen::RowVectorXd sum = Eigen::RowVectorXd::Zero(y.cols());
    for (int j = -radius; j <= radius; ++j) sum += y.row(std::clamp<Eigen::Index>(t + j, 0, y.rows() - 1));
    out.row(t) = sum / (2.0 * radius + 1.0);
  }
  return out;
}

Pairs make_pairs(std::uint64_t seed, bool jitter, int sequences = 40, Eigen::Index dim = 3) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> normal(0.0, 1.0);
  Pairs pairs;
  for (int s = 0; s < sequences; ++s) {
    const Eigen::Index frames = 50 + s % 17;
    FeatureMatrix y(frames, dim);
    Eigen::RowVectorXd state = Eigen::RowVectorXd::Zero(dim);
    for (Eigen::Index t = 0; t < frames; ++t) {
      for (Eigen::Index k = 0; k < dim; ++k) state[k] = 0.8 * state[k] + normal(rng) * (1.0 + static_cast<double>(k));
      y.row(t) = state.array() + 5.0;
    }
    FeatureMatrix x = blur(y, 2);
    if (jitter)
      for (Eigen::Index t = 0; t < frames; ++t)
        for (Eigen::Index k = 0; k < dim; ++k) x(t, k) = y(t, k) + 2.0 * normal(rng);
    pairs.paths.push_back(x);
    pairs.real.push_back(y);
  }
  return pairs;
}

double motion(const std::vector<FeatureMatrix>& tracks, Eigen::Index k) {
  double sum = 0.0;
  for (const FeatureMatrix& y : tracks)
    for (Eigen::Index t = 1; t < y.rows(); ++t) sum += std::pow(y(t, k) - y(t - 1, k), 2);
  return sum;
}

double acceleration(const std::vector<FeatureMatrix>& tracks, Eigen::Index k) {
  double sum = 0.0;
  for (const FeatureMatrix& y : tracks)
    for (Eigen::Index t = 2; t < y.rows(); ++t) sum += std::pow(y(t, k) - 2.0 * y(t - 1, k) + y(t - 2, k), 2);
  return sum;
}

// Σ (y − m)² of feature k: the global variance's sum about the mean m.
double deviation(const std::vector<FeatureMatrix>& tracks, Eigen::Index k, double mean) {
  double sum = 0.0;
  for (const FeatureMatrix& y : tracks) sum += (y.col(k).array() - mean).square().sum();
  return sum;
}

double squared_error(const MotionFilter& filter, const Pairs& pairs, Eigen::Index k) {
  double sum = 0.0;
  for (std::size_t s = 0; s < pairs.paths.size(); ++s)
    sum += (filter.apply(pairs.paths[s]).col(k) - pairs.real[s].col(k)).squaredNorm();
  return sum;
}

std::vector<FeatureMatrix> filtered(const MotionFilter& filter, const Pairs& pairs) {
  std::vector<FeatureMatrix> out;
  for (const FeatureMatrix& x : pairs.paths) out.push_back(filter.apply(x));
  return out;
}

MotionFilter with_taps(const MotionFilter& filter, const Eigen::MatrixXd& taps) {
  nlohmann::json json = filter.to_json();
  json["taps"] = nlohmann::json::array();
  for (Eigen::Index r = 0; r < taps.rows(); ++r) {
    std::vector<double> row(static_cast<std::size_t>(taps.cols()));
    for (Eigen::Index j = 0; j < taps.cols(); ++j) row[static_cast<std::size_t>(j)] = taps(r, j);
    json["taps"].push_back(row);
  }
  return MotionFilter::from_json(json, filter.dim(), "test");
}

// Targets of the real tracks' own velocity and acceleration (the defaults stay below them), and
// no variance bound.
MotionFilterOptions like_the_real_tracks() {
  MotionFilterOptions options;
  options.velocity_target = 1.0;
  options.acceleration_target = 1.0;
  options.variance_target = 0.0;
  return options;
}

TEST(MotionFilter, MovesAndAcceleratesLikeTheRealTracksItWasFittedTo) {
  for (const bool jitter : {false, true}) {
    const Pairs pairs = make_pairs(7, jitter);
    const MotionFilterOptions options = like_the_real_tracks();
    const MotionFilter filter = MotionFilter::fit(pairs.paths, pairs.real, options);
    const auto out = filtered(filter, pairs);
    for (Eigen::Index k = 0; k < 3; ++k) {
      const std::string where = "feature " + std::to_string(k) + (jitter ? " (jittery paths)" : " (smooth paths)");
      const double before = std::sqrt(motion(pairs.paths, k) / motion(pairs.real, k));
      EXPECT_NEAR(std::sqrt(motion(out, k) / motion(pairs.real, k)), 1.0, 1e-6) << where;
      EXPECT_NEAR(std::sqrt(acceleration(out, k) / acceleration(pairs.real, k)), 1.0, 1e-6) << where;
      EXPECT_GT(std::abs(before - 1.0), 0.1) << "the test needs paths that move at another speed";
    }
  }
}

// The same taps without the clamp to the training range (the constraints are on the linear filter).
MotionFilter unclamped(const MotionFilter& filter) {
  nlohmann::json json = filter.to_json();
  json["low"] = std::vector<double>(static_cast<std::size_t>(filter.dim()), -1e9);
  json["high"] = std::vector<double>(static_cast<std::size_t>(filter.dim()), 1e9);
  return MotionFilter::from_json(json, filter.dim(), "test");
}

// Fast targets push a few frames past the training range, where the clamp takes over: measured
// on the linear filter. The velocity is met exactly; the acceleration is a bound: met exactly
// where the velocity-only filter would exceed it, else the velocity-only filter's own.
TEST(MotionFilter, HitsAnyVelocityTargetAndBoundsTheAcceleration) {
  const Pairs pairs = make_pairs(11, false);
  int binding = 0;
  for (const auto& [velocity, accel] :
       {std::pair{0.7, 0.5}, std::pair{1.0, 0.8}, std::pair{1.2, 1.0}, std::pair{1.0, 3.0}, std::pair{0.8, 2.0}}) {
    MotionFilterOptions options;
    options.velocity_target = velocity;
    options.acceleration_target = accel;
    options.variance_target = 0.0;
    const auto out = filtered(unclamped(MotionFilter::fit(pairs.paths, pairs.real, options)), pairs);
    options.acceleration_target = 3.0;
    const auto free = filtered(unclamped(MotionFilter::fit(pairs.paths, pairs.real, options)), pairs);
    const double unbounded = std::sqrt(acceleration(free, 1) / acceleration(pairs.real, 1));
    EXPECT_NEAR(std::sqrt(motion(out, 1) / motion(pairs.real, 1)), velocity, 1e-6);
    const double reached = std::sqrt(acceleration(out, 1) / acceleration(pairs.real, 1));
    EXPECT_NEAR(reached, std::min(accel, unbounded), 1e-6) << velocity << " " << accel;
    binding += unbounded > accel;
  }
  EXPECT_GE(binding, 2) << "the test needs targets where the bound binds";
  EXPECT_LE(binding, 4) << "the test needs targets where it does not";
}

// The variance bound on the linear filter: where the motion constraints leave the filtered paths
// closer to the mean than ρ_g of the reference's RMS deviation (the real tracks, or a spread given
// apart: here the real tracks smoothed, as the phones' mean faces are), the bound is met exactly
// and the velocity still is (the acceleration bound still holds); where they already stray as
// far, the bound changes nothing.
TEST(MotionFilter, StraysFromTheMeanAsFarAsTheVarianceTargetAsks) {
  const Pairs pairs = make_pairs(31, false);
  std::vector<FeatureMatrix> smoothed;
  for (const FeatureMatrix& y : pairs.real) smoothed.push_back(blur(y, 3));
  MotionFilterOptions options;
  options.velocity_target = 0.9;
  options.acceleration_target = 1.1;
  options.variance_target = 0.0;
  const MotionFilter unbounded = unclamped(MotionFilter::fit(pairs.paths, pairs.real, options));
  const auto free = filtered(unbounded, pairs);
  for (const bool real_spread : {true, false}) {
    const std::vector<FeatureMatrix>& reference = real_spread ? pairs.real : smoothed;
    const std::span<const FeatureMatrix> spread =
        real_spread ? std::span<const FeatureMatrix>() : std::span<const FeatureMatrix>(smoothed);
    int binding = 0;
    for (const double variance : {0.5, 1.0, 1.1, 1.3}) {
      options.variance_target = variance;
      const MotionFilter filter = unclamped(MotionFilter::fit(pairs.paths, pairs.real, options, spread));
      const auto out = filtered(filter, pairs);
      for (Eigen::Index k = 0; k < 3; ++k) {
        const std::string where = "feature " + std::to_string(k) + ", target " + std::to_string(variance) +
                                  (real_spread ? " of the real tracks" : " of the smoothed tracks");
        const double m = filter.mean()[k];
        const double before = std::sqrt(deviation(free, k, m) / deviation(reference, k, m));
        const double reached = std::sqrt(deviation(out, k, m) / deviation(reference, k, m));
        if (before < variance) {
          EXPECT_NEAR(reached, variance, 1e-6) << where;
          ++binding;
        } else {
          EXPECT_LT((filter.taps().row(k) - unbounded.taps().row(k)).cwiseAbs().maxCoeff(), 1e-12) << where;
        }
        EXPECT_NEAR(std::sqrt(motion(out, k) / motion(pairs.real, k)), 0.9, 1e-6) << where;
        EXPECT_LE(std::sqrt(acceleration(out, k) / acceleration(pairs.real, k)), 1.1 + 1e-6) << where;
      }
    }
    EXPECT_GE(binding, 3) << "the test needs targets where the bound binds";
    EXPECT_LE(binding, 9) << "the test needs targets where it does not";
  }
  std::vector<FeatureMatrix> short_spread(smoothed.begin(), smoothed.end() - 1);
  EXPECT_THROW(MotionFilter::fit(pairs.paths, pairs.real, options, short_spread), Error);
}

// Perturbed taps of feature k moved back onto two constraints, the velocity RMS `velocity` and
// `second(out) == second_target` (both quadratic in the taps, the mean term having no motion):
// h0 + βd is turned until its second-to-velocity ratio is the target's (bisection on β), then
// scaled onto the velocity. Each must keep both constraints and do no better than `best`.
template <typename Second>
void expect_no_better_taps_on_the_constraints(const MotionFilter& best, const Pairs& pairs, Eigen::Index k,
                                              const Second& second, double velocity, double second_target,
                                              std::uint64_t seed) {
  const double best_error = squared_error(best, pairs, k);
  const double size = best.taps().row(k).norm();
  const auto ratio_error = [&](const Eigen::MatrixXd& taps) {
    const auto out = filtered(with_taps(best, taps), pairs);
    return second(out) / motion(out, k) - second_target / velocity;
  };
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> normal(0.0, 1.0);
  int checked = 0;
  for (int trial = 0; trial < 20; ++trial) {
    Eigen::MatrixXd start = best.taps(), direction = Eigen::MatrixXd::Zero(start.rows(), start.cols());
    for (Eigen::Index j = 0; j < start.cols(); ++j) {
      start(k, j) += 0.01 * size * normal(rng);
      direction(k, j) = size * normal(rng);
    }
    // Bracket a root of the ratio's error along β, then bisect.
    double lo = 0.0, hi = 0.0;
    const double at_zero = ratio_error(start);
    for (double beta = 0.002; beta <= 0.2 && hi == 0.0; beta *= 1.5)
      for (const double candidate : {beta, -beta})
        if (hi == 0.0 && (ratio_error(start + candidate * direction) > 0.0) != (at_zero > 0.0)) hi = candidate;
    if (hi == 0.0) continue;
    for (int iteration = 0; iteration < 100; ++iteration) {
      const double middle = 0.5 * (lo + hi);
      ((ratio_error(start + middle * direction) > 0.0) == (at_zero > 0.0) ? lo : hi) = middle;
    }
    Eigen::MatrixXd taps = start + lo * direction;
    const auto unscaled = filtered(with_taps(best, taps), pairs);
    taps.row(k) *= std::sqrt(velocity / motion(unscaled, k));
    const MotionFilter perturbed = with_taps(best, taps);
    const auto out = filtered(perturbed, pairs);
    ASSERT_NEAR(motion(out, k) / velocity, 1.0, 1e-9);
    ASSERT_NEAR(second(out) / second_target, 1.0, 1e-9);
    EXPECT_GT((taps.row(k) - best.taps().row(k)).norm(), 1e-4 * size) << "trial " << trial << " found the optimum";
    EXPECT_GE(squared_error(perturbed, pairs, k), best_error * (1.0 - 1e-9)) << "trial " << trial;
    ++checked;
  }
  EXPECT_GE(checked, 15) << "too few perturbations could be moved back onto the constraints";
}

// The taps minimise the error among those that move at the velocity target and stray from the
// mean by the variance target (the acceleration bound left loose): perturbed taps, moved back
// onto both constraints (turned until their variance-to-velocity ratio is the target's, then
// scaled onto the velocity), never do better.
TEST(MotionFilter, NoOtherTapsOfTheSameMotionAndVarianceHaveASmallerError) {
  const Pairs pairs = make_pairs(37, false);
  MotionFilterOptions options = like_the_real_tracks();
  options.acceleration_target = 3.0;
  options.variance_target = 1.05;
  const MotionFilter best = unclamped(MotionFilter::fit(pairs.paths, pairs.real, options));
  const Eigen::Index k = 1;
  const double m = best.mean()[k];
  const double target_velocity = motion(pairs.real, k);
  const double target_variance = options.variance_target * options.variance_target * deviation(pairs.real, k, m);
  {
    const auto out = filtered(best, pairs);
    ASSERT_NEAR(deviation(out, k, m) / target_variance, 1.0, 1e-6) << "the test needs the bound to bind";
    ASSERT_LT(acceleration(out, k), 3.0 * 3.0 * acceleration(pairs.real, k)) << "the test needs the bound loose";
  }
  const auto variance = [&](const std::vector<FeatureMatrix>& out) { return deviation(out, k, m); };
  expect_no_better_taps_on_the_constraints(best, pairs, k, variance, target_velocity, target_variance, 41);
}

// Fitted on half the sequences, the filter never moves or accelerates more than the targets on
// them, and on the other half (paths it has not seen, of the same kind) it stays near them rather
// than amplifying their detail.
TEST(MotionFilter, NeverOvershootsAndHoldsOnPathsItWasNotFittedTo) {
  const Pairs pairs = make_pairs(29, false, 80, 4);
  const std::size_t half = pairs.paths.size() / 2;
  const std::vector<FeatureMatrix> fit_paths(pairs.paths.begin(), pairs.paths.begin() + half),
      fit_real(pairs.real.begin(), pairs.real.begin() + half),
      test_paths(pairs.paths.begin() + half, pairs.paths.end()), test_real(pairs.real.begin() + half, pairs.real.end());
  const MotionFilter filter = unclamped(MotionFilter::fit(fit_paths, fit_real, like_the_real_tracks()));
  std::vector<FeatureMatrix> fitted, tested;
  for (const FeatureMatrix& x : fit_paths) fitted.push_back(filter.apply(x));
  for (const FeatureMatrix& x : test_paths) tested.push_back(filter.apply(x));
  for (Eigen::Index k = 0; k < 4; ++k) {
    EXPECT_LE(std::sqrt(motion(fitted, k) / motion(fit_real, k)), 1.0 + 1e-6) << "feature " << k;
    EXPECT_LE(std::sqrt(acceleration(fitted, k) / acceleration(fit_real, k)), 1.0 + 1e-6) << "feature " << k;
    const double held_out = std::sqrt(motion(tested, k) / motion(test_real, k));
    EXPECT_GT(held_out, 0.8) << "feature " << k;
    EXPECT_LT(held_out, 1.2) << "feature " << k;
    EXPECT_LT(std::sqrt(acceleration(tested, k) / acceleration(test_real, k)), 1.2) << "feature " << k;
  }
}

// The taps minimise the error among those meeting both motion constraints: perturbed taps,
// moved back onto them (turned until their acceleration-to-velocity ratio is the real one, then
// scaled onto the velocity), never do better.
TEST(MotionFilter, NoOtherTapsOfTheSameMotionHaveASmallerError) {
  const Pairs pairs = make_pairs(3, false);
  const MotionFilter best = MotionFilter::fit(pairs.paths, pairs.real, like_the_real_tracks());
  const Eigen::Index k = 2;
  const double real_velocity = motion(pairs.real, k), real_acceleration = acceleration(pairs.real, k);
  const auto accelerations = [&](const std::vector<FeatureMatrix>& out) { return acceleration(out, k); };
  expect_no_better_taps_on_the_constraints(best, pairs, k, accelerations, real_velocity, real_acceleration, 5);
}

TEST(MotionFilter, OutputStaysNearTheTrainingRange) {
  const Pairs pairs = make_pairs(13, false);
  const MotionFilter filter = MotionFilter::fit(pairs.paths, pairs.real, MotionFilterOptions{});
  FeatureMatrix wild = pairs.paths.front();
  wild.row(10).setConstant(1e6);
  const FeatureMatrix out = filter.apply(wild);
  double low = 1e300, high = -1e300;
  for (const FeatureMatrix& y : pairs.real) {
    low = std::min(low, y.col(0).minCoeff());
    high = std::max(high, y.col(0).maxCoeff());
  }
  EXPECT_LE(out.col(0).maxCoeff(), high + 0.1 * (high - low) + 1e-9);
  EXPECT_GE(out.col(0).minCoeff(), low - 0.1 * (high - low) - 1e-9);
}

TEST(MotionFilter, EveryModelLearnsOneAndStreamsExactlyItsFilteredPath) {
  const std::vector<track::Track> tracks = testing::two_feature_tracks(17);
  for (const ModelKind kind : {ModelKind::dpds, ModelKind::slds, ModelKind::hmm, ModelKind::arhmm}) {
    auto model = make_model(kind);
    FitOptions options;
    options.max_iterations = 30;
    model->fit(tracks, options);
    ASSERT_NE(model->motion_filter(), nullptr) << kind_name(kind);
    const track::Track& test = tracks.front();
    const FeatureMatrix plain = model->most_likely(test.phones, Generation::plain);
    const FeatureMatrix offline = model->most_likely(test.phones, Generation::smooth);
    EXPECT_GT((offline - plain).cwiseAbs().maxCoeff(), 1e-6) << kind_name(kind) << ": the filter changes nothing";
    EXPECT_LT((model->motion_filter()->apply(plain) - offline).cwiseAbs().maxCoeff(), 1e-12);
    const auto stream = model->stream(Generation::smooth);
    EXPECT_EQ(stream->latency(), static_cast<std::size_t>(MotionFilterOptions{}.future));
    Eigen::Index popped = 0;
    const FeatureMatrix streamed = testing::stream_whole(*stream, test.phones, offline.rows(), offline.cols(), popped);
    ASSERT_EQ(popped, offline.rows()) << kind_name(kind);
    EXPECT_LT((streamed - offline).cwiseAbs().maxCoeff(), 1e-12) << kind_name(kind);
  }
}

TEST(MotionFilter, RoundTripsThroughTheModelFileAndOldFilesLoadWithout) {
  const std::vector<track::Track> tracks = testing::two_feature_tracks(19);
  auto model = make_model(ModelKind::dpds);
  FitOptions options;
  options.max_iterations = 30;
  model->fit(tracks, options);
  nlohmann::json json = model->to_json();
  EXPECT_EQ(json["version"], 3);
  auto reloaded = make_model(ModelKind::dpds);
  reloaded->from_json(json, "model.json");
  ASSERT_NE(reloaded->motion_filter(), nullptr);
  EXPECT_EQ(reloaded->most_likely(tracks[1].phones), model->most_likely(tracks[1].phones));

  nlohmann::json old = json;
  old.erase("motion_filter");
  old.erase("residual_process");
  old["version"] = 1;
  reloaded->from_json(old, "old.json");
  EXPECT_EQ(reloaded->motion_filter(), nullptr);
  EXPECT_EQ(reloaded->most_likely(tracks[1].phones), model->most_likely(tracks[1].phones, Generation::plain));

  for (const char* field : {"taps", "mean", "past"}) {
    nlohmann::json bad = json;
    bad["motion_filter"][field] = "x";
    EXPECT_THROW(reloaded->from_json(bad, "bad.json"), Error) << field;
  }
  nlohmann::json nan = json;
  nan["motion_filter"]["taps"][0][0] = nullptr;
  EXPECT_THROW(reloaded->from_json(nan, "nan.json"), Error);
}

TEST(MotionFilter, CanBeSwitchedOffAndRejectsAbsurdOptions) {
  const std::vector<track::Track> tracks = testing::two_feature_tracks(23);
  auto model = make_model(ModelKind::hmm);
  FitOptions options;
  options.motion_filter.enabled = false;
  model->fit(tracks, options);
  EXPECT_EQ(model->motion_filter(), nullptr);
  EXPECT_FALSE(model->to_json().contains("motion_filter"));
  for (const auto& change : std::vector<std::function<void(MotionFilterOptions&)>>{
           [](MotionFilterOptions& o) { o.past = -1; }, [](MotionFilterOptions& o) { o.future = 51; },
           [](MotionFilterOptions& o) { o.velocity_target = 0.0; },
           [](MotionFilterOptions& o) { o.velocity_target = std::nan(""); },
           [](MotionFilterOptions& o) { o.acceleration_target = 3.5; },
           [](MotionFilterOptions& o) { o.acceleration_target = -1.0; },
           [](MotionFilterOptions& o) { o.variance_target = -0.1; },
           [](MotionFilterOptions& o) { o.variance_target = 3.5; }}) {
    FitOptions bad;
    change(bad.motion_filter);
    EXPECT_THROW(bad.validate(), UsageError);
  }
}

// One past tap, the frame's own and two future taps on feature 0; feature 1 doubles its input
// within [-1, 3]; feature 2 has no gain at rest (taps summing to zero).
MotionFilter known_filter() {
  const nlohmann::json json = {{"past", 1},
                               {"future", 2},
                               {"mean", {1.0, 0.0, 0.0}},
                               {"low", {-100.0, -1.0, -100.0}},
                               {"high", {100.0, 3.0, 100.0}},
                               {"taps", {{0.1, 0.6, 0.2, 0.1}, {0.0, 2.0, 0.0, 0.0}, {-1.0, 1.0, 0.0, 0.0}}}};
  return MotionFilter::from_json(json, 3, "known.json");
}

TEST(MotionFilter, LiveGivesTheFilterOfThePathSoFarForAKnownInput) {
  const MotionFilter filter = known_filter();
  FeatureMatrix step(5, 3);
  step << 1, 0, 0,  //
      1, 1, 0,      //
      2, 2, 5,      //
      2, 0.5, 5,    //
      2, -4, 5;
  const FeatureMatrix live = filter.apply(step, FilterTiming::live);
  // Feature 0 (mean 1): the step from 1 to 2 at frame 2 shows only from frame 2 on, 0.9 of it
  // there (the past tap still sees 1), whole after; offline the future taps see it at frame 1.
  const std::vector<double> expected_0 = {1.0, 1.0, 1.9, 2.0, 2.0};
  // Feature 1: twice the input, clamped to [-1, 3]; feature 2: its step, once.
  const std::vector<double> expected_1 = {0.0, 2.0, 3.0, 1.0, -1.0};
  const std::vector<double> expected_2 = {0.0, 0.0, 5.0, 0.0, 0.0};
  for (Eigen::Index t = 0; t < 5; ++t) {
    EXPECT_NEAR(live(t, 0), expected_0[static_cast<std::size_t>(t)], 1e-12) << "frame " << t;
    EXPECT_NEAR(live(t, 1), expected_1[static_cast<std::size_t>(t)], 1e-12) << "frame " << t;
    EXPECT_NEAR(live(t, 2), expected_2[static_cast<std::size_t>(t)], 1e-12) << "frame " << t;
  }
  EXPECT_NEAR(filter.apply(step)(1, 0), 1.3, 1e-12) << "offline, the future taps see the step coming";
  EXPECT_THROW(filter.apply(FeatureMatrix::Zero(4, 2), FilterTiming::live), Error);
}

// Live, the shipped speaker's filter on its own model's path: every live frame is the offline filter's
// last frame of the path up to it, and the live stream gives exactly those frames, each as soon
// as the unfiltered stream gives its input.
TEST(MotionFilter, LiveIsTheOfflineFilterOfEachPrefixAndStreamsItWithoutLatency) {
  const auto model = load_model(::lipmotion::testing::shipped_model_file("dpds.json"));
  ASSERT_NE(model->motion_filter(), nullptr);
  const MotionFilter& filter = *model->motion_filter();
  ASSERT_GT(filter.future(), 0);
  std::mt19937_64 rng(16);
  const std::vector<phonetics::PhoneId> phones = testing::random_phones(rng, 120);
  const FeatureMatrix plain = model->most_likely(phones, Generation::plain);
  const FeatureMatrix live = model->most_likely(phones, Generation::live);
  for (Eigen::Index t = 0; t < plain.rows(); ++t) {
    const FeatureMatrix prefix = plain.topRows(t + 1);
    EXPECT_LT((filter.apply(prefix).row(t) - live.row(t)).cwiseAbs().maxCoeff(), 1e-12) << "frame " << t;
  }
  EXPECT_GT((live - model->most_likely(phones, Generation::smooth)).cwiseAbs().maxCoeff(), 1e-3)
      << "the live form differs from the offline filter";

  const auto stream = model->stream(Generation::live);
  const auto unfiltered = model->stream(Generation::plain);
  EXPECT_EQ(stream->latency(), unfiltered->latency());
  FeatureMatrix streamed(plain.rows(), plain.cols());
  Eigen::VectorXd scratch(plain.cols());
  Eigen::Index popped = 0, unfiltered_popped = 0;
  for (const phonetics::PhoneId phone : phones) {
    stream->push(phone);
    unfiltered->push(phone);
    while (unfiltered->pop(scratch.data())) ++unfiltered_popped;
    while (popped < plain.rows() && stream->pop(streamed.row(popped).data())) ++popped;
    ASSERT_EQ(popped, unfiltered_popped) << "a frame comes out with its unfiltered input";
  }
  stream->finish();
  while (popped < plain.rows() && stream->pop(streamed.row(popped).data())) ++popped;
  ASSERT_EQ(popped, plain.rows());
  EXPECT_LT((streamed - live).cwiseAbs().maxCoeff(), 1e-12);
}

}  // namespace
}  // namespace lipmotion::dynamics
