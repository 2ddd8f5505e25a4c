#include "speaker/eye_cache.hpp"

#include <cmath>
#include <limits>

#include <gtest/gtest.h>

#include "core/error.hpp"
#include "support/test_support.hpp"

namespace lipmotion::speaker {
namespace {

class EyeCacheTest : public testing::TempDirTest {};

// A frame's eyes: a crop of distinct pixels and 68 points of awkward doubles.
face::EyeFrame eye_frame(std::size_t index, double shift) {
  face::EyeFrame frame;
  frame.index = index;
  frame.x0 = 17, frame.y0 = 5;
  frame.pixels = face::RgbImage(9, 4);
  for (std::size_t i = 0; i < frame.pixels.pixels.size(); ++i) frame.pixels.pixels[i] = std::uint8_t(i * 7 + index);
  frame.points.resize(68, 2);
  for (Eigen::Index p = 0; p < 68; ++p) frame.points.row(p) << 100.0 / 3.0 + double(p) * 0.1 + shift, 1e-7 * double(p);
  return frame;
}

// Ratios with one blink (frames 10 to 14) and a frame without a face.
face::ClipEyes clip_eyes() {
  face::ClipEyes eyes;
  eyes.fps = FrameRate{30000, 1001};
  eyes.ratios.assign(40, 0.3 + 1.0 / 3e4);
  for (std::size_t t = 10; t < 15; ++t) eyes.ratios[t] = 0.1 + 1e-9 * double(t);
  eyes.ratios[30] = std::numeric_limits<double>::quiet_NaN();
  eyes.blinks = face::detect_blinks(eyes.ratios, eyes.fps);
  eyes.closed_and_open.emplace_back(eye_frame(12, 0.0), eye_frame(8, 0.5));
  return eyes;
}

TEST_F(EyeCacheTest, ReadsBackEveryBitAndWritesTheSameBytes) {
  const face::ClipEyes eyes = clip_eyes();
  ASSERT_EQ(eyes.blinks.size(), 1u);
  write_eyes(temp("a.eyes.json"), eyes);
  const face::ClipEyes read = read_eyes(temp("a.eyes.json"));
  EXPECT_EQ(read.fps, eyes.fps);
  ASSERT_EQ(read.ratios.size(), eyes.ratios.size());
  for (std::size_t t = 0; t < eyes.ratios.size(); ++t)
    if (std::isnan(eyes.ratios[t]))
      EXPECT_TRUE(std::isnan(read.ratios[t])) << t;
    else
      EXPECT_EQ(read.ratios[t], eyes.ratios[t]) << t;  // bit for bit
  ASSERT_EQ(read.blinks.size(), 1u);
  EXPECT_EQ(read.blinks[0].deepest, eyes.blinks[0].deepest);
  ASSERT_EQ(read.closed_and_open.size(), 1u);
  for (const auto& [got, want] : {std::pair{&read.closed_and_open[0].first, &eyes.closed_and_open[0].first},
                                  std::pair{&read.closed_and_open[0].second, &eyes.closed_and_open[0].second}}) {
    EXPECT_EQ(got->index, want->index);
    EXPECT_EQ(got->x0, want->x0);
    EXPECT_EQ(got->y0, want->y0);
    EXPECT_TRUE(got->points == want->points);
    EXPECT_EQ(got->pixels.width, want->pixels.width);
    EXPECT_EQ(got->pixels.pixels, want->pixels.pixels);
  }
  const std::string bytes = testing::file_contents(temp("a.eyes.json"));
  write_eyes(temp("a.eyes.json"), read);
  EXPECT_EQ(testing::file_contents(temp("a.eyes.json")), bytes);

  face::ClipEyes no_face;
  no_face.ratios.assign(5, std::numeric_limits<double>::quiet_NaN());
  write_eyes(temp("none.eyes.json"), no_face);
  const face::ClipEyes none = read_eyes(temp("none.eyes.json"));
  EXPECT_EQ(none.ratios.size(), 5u);
  EXPECT_TRUE(none.blinks.empty());
  EXPECT_TRUE(none.closed_and_open.empty());
}

TEST_F(EyeCacheTest, DamagedFilesAreErrorsNamingThem) {
  write_eyes(temp("a.eyes.json"), clip_eyes());
  const std::string good = testing::file_contents(temp("a.eyes.json"));
  auto replaced = [&](const std::string& from, const std::string& to) {
    std::string text = good;
    const std::size_t at = text.find(from);
    EXPECT_NE(at, std::string::npos) << from;
    return text.replace(at, from.size(), to);
  };
  const std::vector<std::string> damaged{"",
                                         "garbage\n",
                                         good.substr(0, good.size() / 2),
                                         replaced("lipmotion-eyes", "lipmotion-blinks"),
                                         replaced("\"version\":1", "\"version\":2"),
                                         replaced("\"fps\":\"30000/1001\"", "\"fps\":\"-5\""),
                                         replaced("[0.30003", "[\"x\""),
                                         replaced("\"frame\":12", "\"frame\":99999"),
                                         replaced("\"points\":[", "\"points\":[1,"),
                                         replaced("a.eyes.0.closed.png", "../a.eyes.0.closed.png"),
                                         replaced("a.eyes.0.open.png", "missing.png")};
  for (std::size_t k = 0; k < damaged.size(); ++k) {
    testing::write_file(temp("bad.eyes.json"), damaged[k]);
    try {
      read_eyes(temp("bad.eyes.json"));
      ADD_FAILURE() << "case " << k << " was read";
    } catch (const Error& e) {
      const std::string what = e.what();
      EXPECT_TRUE(what.find("bad.eyes.json") != std::string::npos || what.find("missing.png") != std::string::npos)
          << k << ": " << what;
    }
  }
}

}  // namespace
}  // namespace lipmotion::speaker
