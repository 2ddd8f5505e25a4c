#include "face/blink_model.hpp"

#include <cmath>
#include <fstream>
#include <limits>

#include <gtest/gtest.h>

#include "core/error.hpp"
#include "support/test_support.hpp"

namespace lipmotion::face {
namespace {

constexpr FrameRate kFps{25, 1};
constexpr double kOpen = 0.3;

// An open eye's ratio with dips of the given closures starting at `at`.
std::vector<double> ratios_with_dip(std::size_t frames, std::size_t at, const std::vector<double>& closures) {
  std::vector<double> ratios(frames, kOpen);
  for (std::size_t i = 0; i < closures.size(); ++i) ratios[at + i] = kOpen * (1 - closures[i]);
  return ratios;
}

TEST(BlinkDetector, FindsShortDeepDipsOfTheEyeAspectRatio) {
  const std::vector<double> blink{0.12, 0.3, 0.6, 0.4, 0.15, 0.05};
  std::vector<double> ratios = ratios_with_dip(75, 20, blink);
  auto blinks = detect_blinks(ratios, kFps);
  ASSERT_EQ(blinks.size(), 1u);
  EXPECT_EQ(blinks[0].start, 20u);  // widened to the frames closed by kBlinkEdgeClosure
  EXPECT_EQ(blinks[0].deepest, 22u);
  EXPECT_EQ(blinks[0].end, 25u);
  EXPECT_NEAR(blinks[0].depth, 0.6, 1e-12);

  // Too shallow: closed by a quarter at most.
  EXPECT_TRUE(detect_blinks(ratios_with_dip(75, 20, {0.15, 0.25, 0.15}), kFps).empty());
  // Too long: eyes shut for a second is not a blink.
  EXPECT_TRUE(detect_blinks(ratios_with_dip(75, 20, std::vector<double>(25, 0.6)), kFps).empty());
  // At the clip's ends, or beside a frame without a face, it may be longer than it looks.
  EXPECT_TRUE(detect_blinks(ratios_with_dip(75, 0, blink), kFps).empty());
  EXPECT_TRUE(detect_blinks(ratios_with_dip(75, 71, {0.12, 0.3, 0.6, 0.4}), kFps).empty());
  ratios[19] = std::numeric_limits<double>::quiet_NaN();
  EXPECT_TRUE(detect_blinks(ratios, kFps).empty());
  // Two blinks, and no face at all.
  ratios = ratios_with_dip(75, 10, blink);
  for (std::size_t i = 0; i < blink.size(); ++i) ratios[50 + i] = kOpen * (1 - blink[i]);
  blinks = detect_blinks(ratios, kFps);
  ASSERT_EQ(blinks.size(), 2u);
  EXPECT_EQ(blinks[1].deepest, 52u);
  EXPECT_TRUE(detect_blinks(std::vector<double>(75, std::numeric_limits<double>::quiet_NaN()), kFps).empty());
  EXPECT_TRUE(detect_blinks({}, kFps).empty());
}

TEST(BlinkDetector, EyeAspectRatioOfDlibsSixPointsPerEye) {
  Points p = Points::Zero(68, 2);
  // Both eyes 4 wide and 1 high: (1 + 1) / (2 · 4).
  for (int first : {36, 42}) {
    const double x = first == 36 ? 0 : 10;
    p.row(first) << x, 0;
    p.row(first + 1) << x + 1, -0.5;
    p.row(first + 2) << x + 3, -0.5;
    p.row(first + 3) << x + 4, 0;
    p.row(first + 4) << x + 3, 0.5;
    p.row(first + 5) << x + 1, 0.5;
  }
  EXPECT_NEAR(eye_aspect_ratio(p), 0.25, 1e-12);
}

// The shipped face model's mean frame, and dlib on the embedded clip bbir7s, in which the speaker
// blinks at frame 31 (and closes the eyes again until frame 46) and at frame 66.
class BlinkLearning : public testing::TempDirTest {
 protected:
  static void SetUpTestSuite() {
    aam_ = new AamModel(AamModel::load(testing::shipped_model_file("face.aam")));
    landmarker_ = new DlibLandmarker();
    frame_ = new BlinkPatchFrame(*aam_, testing::shipped_model_file("face.aam"), *landmarker_);
  }
  static void TearDownTestSuite() {
    delete frame_;
    delete landmarker_;
    delete aam_;
  }
  static AamModel* aam_;
  static DlibLandmarker* landmarker_;
  static BlinkPatchFrame* frame_;
};
AamModel* BlinkLearning::aam_ = nullptr;
DlibLandmarker* BlinkLearning::landmarker_ = nullptr;
BlinkPatchFrame* BlinkLearning::frame_ = nullptr;

TEST_F(BlinkLearning, FindsTheBlinksOfAnEmbeddedClipAndLearnsTheirLook) {
  const ClipEyes eyes = observe_eyes(testing::sample_video("bbir7s"), *landmarker_, 10);
  ASSERT_EQ(eyes.ratios.size(), 75u);
  ASSERT_EQ(eyes.blinks.size(), 2u);
  EXPECT_NEAR(double(eyes.blinks[0].deepest), 31, 1);
  EXPECT_NEAR(double(eyes.blinks[1].deepest), 66, 1);
  EXPECT_EQ(eyes.fps, kFps) << "the clip's own rate";
  ASSERT_EQ(eyes.closed_and_open.size(), 2u);
  for (std::size_t k = 0; k < 2; ++k) {
    const auto& [closed, open] = eyes.closed_and_open[k];
    EXPECT_EQ(closed.index, eyes.blinks[k].deepest);
    EXPECT_LT(eye_aspect_ratio(closed.points), eye_aspect_ratio(open.points));
    // The crop holds the eyes, and not the whole frame.
    for (int p = 36; p < 48; ++p) {
      EXPECT_GE(closed.points(p, 0), closed.x0);
      EXPECT_LT(closed.points(p, 0), closed.x0 + closed.pixels.width);
      EXPECT_GE(closed.points(p, 1), closed.y0);
      EXPECT_LT(closed.points(p, 1), closed.y0 + closed.pixels.height);
    }
    EXPECT_LT(closed.pixels.width * closed.pixels.height, 360 * 288 / 4);
  }

  // Five copies of it: its rate, its blinks' durations, and a patch of closed eyes that differs
  // from the mean frame's open eyes where the mask is whole.
  const BlinkModel model = BlinkModel::learn(std::vector<ClipEyes>(5, eyes), *frame_);
  EXPECT_EQ(model.blinks, 10u);
  EXPECT_NEAR(model.rate_per_minute, 2 / 3.0 * 60, 1e-9);
  EXPECT_GT(model.duration_mean, 0.04);
  EXPECT_LT(model.duration_mean, 0.5);
  EXPECT_EQ(*std::max_element(model.closure.begin(), model.closure.end()), 1.0);
  EXPECT_EQ(model.closure.front(), 0.0);
  EXPECT_EQ(model.closure.back(), 0.0);
  EXPECT_EQ(model.frame_width, aam_->mean_frame.width);
  double inside = 0, n_inside = 0;
  for (int y = 0; y < model.patch.height; ++y)
    for (int x = 0; x < model.patch.width; ++x) {
      const std::uint8_t* closed = model.patch.at(x, y);
      const std::uint8_t* open = aam_->mean_frame.at(model.x0 + x, model.y0 + y);
      double d = 0;
      for (int c = 0; c < 3; ++c) d += std::abs(int(closed[c]) - int(open[c]));
      if (model.alpha[std::size_t(y * model.patch.width + x)] == 255) inside += d, n_inside += 1;
    }
  ASSERT_GT(n_inside, 0);
  EXPECT_GT(inside / n_inside, 10.0) << "the lids come down over the dark of the eyes";

  EXPECT_THROW(BlinkModel::learn({eyes}, *frame_), Error);  // two blinks are too few

  // Clips at another rate count for the rate (per second of their own) and the look; the model
  // keeps the rate of most clips.
  ClipEyes faster = eyes;
  faster.fps = FrameRate{50, 1};
  const BlinkModel mixed = BlinkModel::learn({eyes, eyes, faster, eyes, faster}, *frame_);
  EXPECT_EQ(mixed.fps, kFps);
  EXPECT_EQ(mixed.blinks, 10u);
  EXPECT_NEAR(mixed.rate_per_minute, 10 / (3 * 3.0 + 2 * 1.5) * 60, 1e-9);
  EXPECT_EQ(mixed.closure, model.closure) << "the profile from the clips at its rate";
}

class BlinkModelTest : public testing::TempDirTest {};

BlinkModel small_model() {
  BlinkModel model;
  model.fps = kFps;
  model.rate_per_minute = 20;
  model.interval_shape = 2;
  model.duration_mean = 0.12, model.duration_sd = 0.03;
  model.closure = {0, 0.5, 1, 0.6, 0.2, 0};
  model.clips = 3, model.frames = 225, model.blinks = 4;
  model.frame_width = 40, model.frame_height = 30;
  model.x0 = 10, model.y0 = 8;
  model.patch = RgbImage(12, 6, 200);
  model.alpha.assign(12 * 6, 255);
  for (int x = 0; x < 12; ++x) model.alpha[std::size_t(x)] = std::uint8_t(20 * x);
  return model;
}

TEST_F(BlinkModelTest, SampledBlinksFollowTheRateAndProfileAndTheSeed) {
  const BlinkModel model = small_model();
  std::vector<double> closures(25 * 600), again(closures.size());
  model.sample_closure(kFps, 7, closures);
  model.sample_closure(kFps, 7, again);
  EXPECT_EQ(closures, again);
  std::size_t blinks = 0;
  for (std::size_t f = 1; f < closures.size(); ++f) {
    EXPECT_GE(closures[f], 0.0);
    EXPECT_LE(closures[f], 1.0);
    blinks += closures[f] > 0 && closures[f - 1] == 0;
  }
  EXPECT_NEAR(double(blinks), 20 * 10, 40);  // ten minutes at 20 a minute
  model.sample_closure(kFps, 8, again);
  EXPECT_NE(closures, again);
  // At 50 fps the same blinks, in twice the frames.
  std::vector<double> fast(2 * closures.size());
  model.sample_closure(FrameRate{50, 1}, 7, fast);
  for (std::size_t f = 0; f < 1000; ++f) EXPECT_NEAR(fast[2 * f], closures[f], 1e-9);
}

TEST_F(BlinkModelTest, DrawnBlinkChangesThePatchUnderItsPoseOnly) {
  const BlinkModel model = small_model();
  const RgbImage background(40, 30, 50);
  RgbImage target = background;
  draw_blink(model, 0, Similarity{}, target);
  EXPECT_EQ(target.pixels, background.pixels);
  const Similarity moved{1, 0, 5, 3};
  draw_blink(model, 1, moved, target);
  for (int y = 0; y < 30; ++y)
    for (int x = 0; x < 40; ++x) {
      const bool in_patch = x >= 15 && x < 27 && y >= 11 && y < 17;
      const bool changed = target.at(x, y)[0] != 50;
      if (!in_patch) {
        EXPECT_FALSE(changed) << x << "," << y;
      } else if (y > 11) {  // the first row's mask fades from 0
        EXPECT_TRUE(changed) << x << "," << y;
      }
    }
  EXPECT_EQ(target.at(20, 14)[1], 200);  // fully masked, fully closed: the patch
  RgbImage half = background;
  draw_blink(model, 0.5, moved, half);
  EXPECT_EQ(half.at(20, 14)[1], 125);
}

TEST_F(BlinkModelTest, SaveLoadRoundTripAndBadFiles) {
  const BlinkModel model = small_model();
  model.save(temp("blinks.json"));
  const BlinkModel back = BlinkModel::load(temp("blinks.json"));
  EXPECT_EQ(back.fps, model.fps);
  EXPECT_EQ(back.rate_per_minute, model.rate_per_minute);
  EXPECT_EQ(back.interval_shape, model.interval_shape);
  EXPECT_EQ(back.closure, model.closure);
  EXPECT_EQ(back.blinks, model.blinks);
  EXPECT_EQ(back.x0, model.x0);
  EXPECT_EQ(back.patch.pixels, model.patch.pixels);
  EXPECT_EQ(back.alpha, model.alpha);

  const auto message_of = [&](const std::string& content) {
    std::ofstream(temp("bad.json")) << content;
    try {
      BlinkModel::load(temp("bad.json"));
    } catch (const Error& e) {
      EXPECT_EQ(e.file(), temp("bad.json"));
      return std::string(e.what());
    }
    return std::string("no error");
  };
  const std::string good = testing::file_contents(temp("blinks.json"));
  const auto replaced = [&](const std::string& from, const std::string& to) {
    std::string s = good;
    const auto at = s.find(from);
    EXPECT_NE(at, std::string::npos) << from;
    return s.replace(at, from.size(), to);
  };
  EXPECT_NE(message_of("").find("not a blinks file"), std::string::npos);
  EXPECT_NE(message_of(good.substr(0, good.size() / 2)).find("not a blinks file"), std::string::npos);
  EXPECT_NE(message_of("{\"format\": \"lipmotion-head-motion\", \"version\": 1}").find("not a blinks file"),
            std::string::npos);
  EXPECT_NE(message_of(replaced("\"version\": 1", "\"version\": 7")).find("version"), std::string::npos);
  EXPECT_NE(message_of(replaced("\"rate_per_minute\": 20.0", "\"rate_per_minute\": 1e9")).find("rate_per_minute"),
            std::string::npos);
  EXPECT_NE(message_of(replaced("\"closure\": [", "\"closure\": [2,")).find("closure"), std::string::npos);
  EXPECT_NE(message_of(replaced("\"width\": 12", "\"width\": 13")).find("row 0"), std::string::npos);
  EXPECT_NE(message_of(replaced("\"height\": 6", "\"height\": 5")).find("rows"), std::string::npos);
  EXPECT_NE(message_of(replaced("\"x\": 10", "\"x\": 35")).find("width"), std::string::npos);
  EXPECT_NE(message_of(replaced("c8c8c8", "c8zzc8")).find("hexadecimal"), std::string::npos);
  EXPECT_NE(message_of(replaced("\"patch\"", "\"patches\"")).find("patch"), std::string::npos);
  EXPECT_THROW(BlinkModel::load(temp("missing.json")), Error);
}

}  // namespace
}  // namespace lipmotion::face
