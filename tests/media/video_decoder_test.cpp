#include "media/video_decoder.hpp"

#include <cmath>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "core/error.hpp"
#include "media_test_files.hpp"
#include "support/test_support.hpp"

namespace lipmotion::media {
namespace {
using ::testing::HasSubstr;
using testing::run_ffmpeg;
using testing::sample_video;

class VideoDecoderTest : public testing::TempDirTest {};

std::string read_error(const std::filesystem::path& path) {
  return testing::error_about(path, [&] { read_video_frames(path); });
}

TEST_F(VideoDecoderTest, GridClipHas75FramesAt25fps) {
  VideoDecoder decoder(sample_video("bbie9s"));
  EXPECT_EQ(decoder.frame_rate().num, 25);
  EXPECT_EQ(decoder.frame_rate().den, 1);
  EXPECT_EQ(decoder.width(), 360);
  EXPECT_EQ(decoder.height(), 288);
  EXPECT_EQ(decoder.frame_count_estimate(), 75);
  EXPECT_NEAR(decoder.duration(), 3.0, 1e-6);

  VideoFrame frame;
  std::int64_t count = 0;
  const std::uint8_t* buffer = nullptr;
  while (decoder.next_frame(frame)) {
    ASSERT_EQ(frame.index, count);
    ASSERT_NEAR(frame.time, count * 0.04, 1e-9);
    ASSERT_EQ(frame.width, 360);
    ASSERT_EQ(frame.height, 288);
    ASSERT_EQ(frame.rgb.size(), 360u * 288u * 3u);
    ASSERT_FALSE(frame.damaged);
    if (count == 0) buffer = frame.rgb.data();
    ASSERT_EQ(frame.rgb.data(), buffer) << "the frame buffer is reused";
    ++count;
  }
  EXPECT_EQ(count, 75);
  EXPECT_EQ(decoder.damaged_frames(), 0);
  EXPECT_FALSE(decoder.next_frame(frame));
}

TEST_F(VideoDecoderTest, DamageInsideARecordingIsConcealedAndMarked) {
  const std::filesystem::path corpus = testing::shared_corpus_dir();
  if (corpus.empty()) GTEST_SKIP() << "needs ../shared/data/grid_s1";
  // GRID s1 sgib8n has one damaged frame (46) that FFmpeg conceals.
  VideoDecoder decoder(corpus / "video" / "sgib8n.mpg");
  VideoFrame frame;
  std::vector<std::int64_t> damaged;
  while (decoder.next_frame(frame)) {
    if (frame.damaged) damaged.push_back(frame.index);
  }
  EXPECT_EQ(frame.index, 74);
  EXPECT_EQ(damaged, std::vector<std::int64_t>{46});
  EXPECT_EQ(decoder.damaged_frames(), 1);
}

TEST_F(VideoDecoderTest, NtscRateAndColoursSurviveDecoding) {
  // A flat colour at 30000/1001 fps: every decoded pixel is that colour (within YUV rounding).
  ASSERT_TRUE(run_ffmpeg("-f lavfi -i \"color=c=0xC04020:size=64x48:rate=30000/1001:duration=1\" -c:v mpeg4 -q:v 1 " +
                         temp("ntsc.mp4").string()));
  VideoDecoder decoder(temp("ntsc.mp4"));
  EXPECT_EQ(decoder.frame_rate().num, 30000);
  EXPECT_EQ(decoder.frame_rate().den, 1001);
  const std::vector<VideoFrame> frames = read_video_frames(temp("ntsc.mp4"));
  ASSERT_EQ(frames.size(), 30u);
  EXPECT_NEAR(frames.back().time, 29 * 1001.0 / 30000.0, 1e-6);
  const std::uint8_t* centre = frames[10].pixel(32, 24);
  EXPECT_NEAR(centre[0], 0xC0, 6);
  EXPECT_NEAR(centre[1], 0x40, 6);
  EXPECT_NEAR(centre[2], 0x20, 6);
}

TEST_F(VideoDecoderTest, AudioOnlyFileHasNoVideoStream) {
  testing::write_pcm_wav(temp("speech.wav"), 16000, 1, std::vector<std::int16_t>(1600, 100));
  EXPECT_THAT(read_error(temp("speech.wav")), HasSubstr("no video stream"));
}

TEST_F(VideoDecoderTest, TruncatedMpgIsReportedNotConcealed) {
  testing::write_prefix(sample_video("bbie9s"), temp("half.mpg"),
                        std::filesystem::file_size(sample_video("bbie9s")) / 2);
  EXPECT_THAT(read_error(temp("half.mpg")), HasSubstr("truncated video"));
}

TEST_F(VideoDecoderTest, StreamWithoutFrames) {
  // A container whose video stream has no packets: FFmpeg cannot even tell its size.
  ASSERT_TRUE(
      run_ffmpeg("-f lavfi -i \"color=c=red:size=32x32:rate=25\" -frames:v 0 -c:v mpeg4 " + temp("none.mp4").string()));
  EXPECT_THAT(read_error(temp("none.mp4")), HasSubstr("no video"));
}

}  // namespace
}  // namespace lipmotion::media
