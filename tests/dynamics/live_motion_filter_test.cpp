// The motion filter's live form against its definition (dynamics/live_motion_filter.hpp): frame t
// is the offline filter's frame t of the path cut at t (its future inputs the newest frame),
// within the filter's bounds, and it streams that with no latency of its own.
#include "dynamics/live_motion_filter.hpp"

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

TEST(LiveMotionFilter, GivesTheFilterOfThePathSoFarForAKnownInput) {
  const MotionFilter filter = known_filter();
  FeatureMatrix step(5, 3);
  step << 1, 0, 0,  //
      1, 1, 0,      //
      2, 2, 5,      //
      2, 0.5, 5,    //
      2, -4, 5;
  const FeatureMatrix live = LiveMotionFilter(filter).apply(step);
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
  EXPECT_THROW(LiveMotionFilter{filter}.apply(FeatureMatrix::Zero(4, 2)), Error);
}

// The shipped speaker's filter on its own model's path: every live frame is the offline filter's
// last frame of the path up to it, and the live stream gives exactly those frames, each as soon
// as the unfiltered stream gives its input.
TEST(LiveMotionFilter, IsTheOfflineFilterOfEachPrefixAndStreamsItWithoutLatency) {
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
