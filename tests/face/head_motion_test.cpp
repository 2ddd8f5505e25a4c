#include "face/head_motion.hpp"

#include <cmath>
#include <fstream>
#include <random>

#include <gtest/gtest.h>

#include "core/error.hpp"
#include "support/test_support.hpp"

namespace lipmotion::face {
namespace {

class HeadMotionTest : public testing::TempDirTest {};

// Clips whose poses follow known AR(2) processes about a clip-specific mean pose.
std::vector<std::vector<FramePose>> synthetic_clips(const HeadMotionModel& truth, int clips, int frames) {
  std::mt19937_64 random(7);
  std::normal_distribution<double> normal;
  std::vector<std::vector<FramePose>> result;
  for (int c = 0; c < clips; ++c) {
    const Similarity mean = Similarity::from_pose(2.0 + 0.1 * c, 0.01 * c, 150 + c, 120 - c);
    const std::vector<HeadOffset> offsets = truth.sample(std::size_t(frames), truth.fps, std::uint64_t(c + 1));
    std::vector<FramePose> poses;
    for (int f = 0; f < frames; ++f) poses.push_back({f % 37 != 36, offsets[std::size_t(f)].applied_to(mean), 1, 0, 0});
    result.push_back(std::move(poses));
  }
  return result;
}

HeadMotionModel known_motion() {
  HeadMotionModel truth;
  truth.components = {{{1.2, -0.4, 0.002}, {0.9, 0.0, 0.003}, {1.5, -0.6, 0.004}, {0.5, 0.2, 0.005}}};
  return truth;
}

TEST_F(HeadMotionTest, LearnsTheAutoregressiveProcessesOfTrackedPoses) {
  const HeadMotionModel truth = known_motion();
  const HeadMotionModel learnt = HeadMotionModel::learn(synthetic_clips(truth, 40, 400), FrameRate{25, 1});
  EXPECT_EQ(learnt.clips, 40u);
  for (int c = 0; c < HeadMotionModel::kComponents; ++c) {
    SCOPED_TRACE(HeadMotionModel::component_names()[c]);
    EXPECT_NEAR(learnt.components[c].a1, truth.components[c].a1, 0.05);
    EXPECT_NEAR(learnt.components[c].a2, truth.components[c].a2, 0.05);
    EXPECT_NEAR(learnt.components[c].innovation_sd / truth.components[c].innovation_sd, 1.0, 0.05);
  }
}

TEST_F(HeadMotionTest, SamplesHaveTheStationarySpreadAndRepeatForASeed) {
  const HeadMotionModel truth = known_motion();
  const auto a = truth.sample(20000, FrameRate{25, 1}, 3), b = truth.sample(20000, FrameRate{25, 1}, 3);
  double sum2 = 0;
  for (std::size_t f = 0; f < a.size(); ++f) {
    ASSERT_EQ(a[f].dx, b[f].dx);
    sum2 += a[f].dx * a[f].dx;
  }
  EXPECT_NEAR(std::sqrt(sum2 / double(a.size())) / truth.components[2].stationary_sd(), 1.0, 0.1);
  // At twice the rate, the motion is the same path, interpolated.
  const auto fast = truth.sample(200, FrameRate{50, 1}, 3);
  for (std::size_t f = 0; f < 100; ++f) EXPECT_NEAR(fast[2 * f].rotation, a[f].rotation, 1e-12);
}

TEST_F(HeadMotionTest, SaveLoadRoundTripAndBadFiles) {
  HeadMotionModel model = HeadMotionModel::learn(synthetic_clips(known_motion(), 5, 100), FrameRate{30000, 1001});
  model.save(temp("head_motion.json"));
  const HeadMotionModel back = HeadMotionModel::load(temp("head_motion.json"));
  EXPECT_EQ(back.fps, model.fps);
  EXPECT_EQ(back.frames, model.frames);
  for (int c = 0; c < HeadMotionModel::kComponents; ++c)
    EXPECT_NEAR(back.components[c].a1, model.components[c].a1, 1e-12);

  const auto message_of = [&](const std::string& content) {
    std::ofstream(temp("bad.json")) << content;
    try {
      HeadMotionModel::load(temp("bad.json"));
    } catch (const Error& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  const std::string good = testing::file_contents(temp("head_motion.json"));
  EXPECT_NE(message_of("").find("not a head-motion file"), std::string::npos);
  EXPECT_NE(message_of(good.substr(0, good.size() / 2)).find("not a head-motion file"), std::string::npos);
  EXPECT_NE(message_of("{\"format\": \"lipmotion-face\"}").find("not a head-motion file"), std::string::npos);
  std::string future = good;
  future.replace(future.find("\"version\": 1"), 12, "\"version\": 9");
  EXPECT_NE(message_of(future).find("version"), std::string::npos);
  std::string exploding = good;
  const auto ar = exploding.find("\"ar\": [");
  exploding.replace(ar, exploding.find(']', ar) - ar + 1, "\"ar\": [1.5, 0.5]");
  EXPECT_NE(message_of(exploding).find("not a stationary process"), std::string::npos);
  // Stationary, but at its edge: a spread that would throw the face off the frame.
  std::string edge = good;
  const auto first = edge.find("\"ar\": [");
  edge.replace(first, edge.find(']', first) - first + 1, "\"ar\": [0.9999999999, 0]");
  EXPECT_NE(message_of(edge).find("stationary spread"), std::string::npos) << message_of(edge);
  EXPECT_THROW(HeadMotionModel::load(temp("missing.json")), Error);
}

TEST_F(HeadMotionTest, TooFewTrackedFramesAreRefused) {
  std::vector<std::vector<FramePose>> clips = synthetic_clips(known_motion(), 1, 40);
  EXPECT_THROW(HeadMotionModel::learn(clips, FrameRate{25, 1}), Error);
  clips = {std::vector<FramePose>(500)};  // no face found in any frame
  EXPECT_THROW(HeadMotionModel::learn(clips, FrameRate{25, 1}), Error);
}

TEST_F(HeadMotionTest, MovedImageIsTheSourceUnderTheMotion) {
  RgbImage source(40, 30);
  for (int y = 0; y < 30; ++y)
    for (int x = 0; x < 40; ++x) source.at(x, y)[0] = std::uint8_t(5 * x), source.at(x, y)[1] = std::uint8_t(7 * y);
  RgbImage moved;
  move_image(source.view(), Similarity{1, 0, 3, -2}, moved);
  ASSERT_EQ(moved.width, 40);
  EXPECT_EQ(moved.at(10, 10)[0], source.at(7, 12)[0]);
  EXPECT_EQ(moved.at(10, 10)[1], source.at(7, 12)[1]);
  move_image(source.view(), Similarity{}, moved);
  EXPECT_EQ(moved.pixels, source.pixels);
}

}  // namespace
}  // namespace lipmotion::face
