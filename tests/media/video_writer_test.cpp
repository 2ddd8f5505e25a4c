#include "media/video_writer.hpp"

#include <cstdint>
#include <vector>

#include <gtest/gtest.h>

#include "media/video_decoder.hpp"
#include "support/test_support.hpp"

namespace lipmotion::media {
namespace {

class VideoWriterTest : public testing::TempDirTest {};

// Writes `count` frames whose brightness encodes their index, with a second of sound when asked.
void write_numbered_frames(const std::filesystem::path& path, int count, FrameRate fps, bool sound) {
  constexpr int kWidth = 64, kHeight = 48;
  VideoWriter writer(path, kWidth, kHeight, fps);
  if (sound) writer.set_audio(std::vector<float>(16000, 0.f), 16000);
  std::vector<std::uint8_t> rgb(std::size_t(kWidth) * kHeight * 3);
  for (int f = 0; f < count; ++f) {
    std::fill(rgb.begin(), rgb.end(), std::uint8_t(20 + 8 * (f % 25)));
    writer.write_frame(rgb.data(), kWidth * 3);
  }
  writer.finish();
  EXPECT_EQ(writer.frames_written(), count);
}

// Every frame decoded, the last one included, and the container's length covering them all.
void expect_all_frames(const std::filesystem::path& path, int count, FrameRate fps) {
  VideoDecoder decoder(path);
  VideoFrame frame;
  int decoded = 0;
  while (decoder.next_frame(frame)) {
    EXPECT_NEAR(frame.pixel(32, 24)[0], 20 + 8 * (decoded % 25), 4) << "frame " << decoded;
    ++decoded;
  }
  EXPECT_EQ(decoded, count);
  EXPECT_EQ(decoder.frame_count_estimate(), count);
  EXPECT_NEAR(decoder.duration(), fps.frame_time(count), 0.5 * fps.frame_duration());
}

TEST_F(VideoWriterTest, Mp4HoldsEveryFrameAt25Fps) {
  write_numbered_frames(temp("a.mp4"), 75, FrameRate{25, 1}, false);
  expect_all_frames(temp("a.mp4"), 75, FrameRate{25, 1});
}

TEST_F(VideoWriterTest, Mp4WithSoundHoldsEveryFrameAtNtscRate) {
  write_numbered_frames(temp("b.mp4"), 31, FrameRate{30000, 1001}, true);
  expect_all_frames(temp("b.mp4"), 31, FrameRate{30000, 1001});
}

TEST_F(VideoWriterTest, SingleFrameVideoKeepsItsFrame) {
  write_numbered_frames(temp("c.mp4"), 1, FrameRate{25, 1}, false);
  expect_all_frames(temp("c.mp4"), 1, FrameRate{25, 1});
}

}  // namespace
}  // namespace lipmotion::media
