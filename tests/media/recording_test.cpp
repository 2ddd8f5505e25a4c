// What users bring from phones, webcams and browsers: every audio format decodes to the sound of
// the original, and a copy of each cut short is still refused; videos in every usual size, rate
// and codec, rotated and at a variable frame rate, come out upright at their nominal rate. All
// made at test time from the embedded clip by the ffmpeg CLI.
#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <numeric>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "core/error.hpp"
#include "media/audio_decoder.hpp"
#include "media/video_decoder.hpp"
#include "media_test_files.hpp"
#include "support/test_support.hpp"

namespace lipmotion::media {
namespace {
namespace fs = std::filesystem;
using ::testing::HasSubstr;
using testing::sample_video;
using testing::transcode;

struct AudioFormat {
  std::string name;
  std::string file;
  std::string options;  // ffmpeg's, making `file` from the embedded clip
  int sample_rate;      // of the file's stream
  int frame;            // samples of the codec's largest frame: how far its length may differ
};

void PrintTo(const AudioFormat& format, std::ostream* out) { *out << format.name; }

// The embedded clip's sound is 44.1 kHz stereo.
const AudioFormat kAudioFormats[] = {
    {"mp3", "a.mp3", "-vn -c:a libmp3lame -b:a 128k", 44100, 1152},
    // faststart puts the index first, so that a cut copy still opens and its length gives it away.
    {"aac_m4a_48k", "a.m4a", "-vn -c:a aac -ar 48000 -movflags +faststart", 48000, 1024},
    {"aac_mp4_h264", "av.mp4", "-c:v libx264 -preset ultrafast -c:a aac -movflags +faststart", 44100, 1024},
    {"opus_webm", "a.webm", "-vn -c:a libopus", 48000, 960},
    {"vp9_opus_webm", "av.webm", "-c:v libvpx-vp9 -deadline realtime -cpu-used 8 -b:v 200k -c:a libopus", 48000, 960},
    {"vorbis_webm", "v.webm", "-vn -c:a libvorbis", 44100, 2048},
    {"vorbis_ogg", "a.ogg", "-vn -c:a libvorbis", 44100, 2048},
    {"opus_ogg", "o.ogg", "-vn -c:a libopus", 48000, 960},
    {"flac", "a.flac", "-vn -c:a flac", 44100, 0},
    {"wav_48k", "a.wav", "-vn -ar 48000 -c:a pcm_s16le", 48000, 0},
};

class AudioFormatTest : public testing::TempDirTest, public ::testing::WithParamInterface<AudioFormat> {
 protected:
  fs::path make() {
    const fs::path path = temp(GetParam().file);
    EXPECT_TRUE(transcode(sample_video("bbie9s"), GetParam().options, path)) << path;
    return path;
  }
};

// The largest normalized correlation of `a` and `b` shifted by up to `lags` samples either way.
double best_correlation(const std::vector<float>& a, const std::vector<float>& b, int lags) {
  double best = -1.0;
  for (int lag = -lags; lag <= lags; ++lag) {
    double ab = 0, aa = 0, bb = 0;
    for (std::size_t i = static_cast<std::size_t>(std::max(0, -lag)); i < a.size(); ++i) {
      const std::size_t j = i + static_cast<std::size_t>(lag);
      if (j >= b.size()) break;
      ab += static_cast<double>(a[i]) * b[j];
      aa += static_cast<double>(a[i]) * a[i];
      bb += static_cast<double>(b[j]) * b[j];
    }
    if (aa > 0 && bb > 0) best = std::max(best, ab / std::sqrt(aa * bb));
  }
  return best;
}

TEST_P(AudioFormatTest, DecodesToTheOriginalsSoundAndLength) {
  const AudioClip original = decode_audio(sample_video("bbie9s"));
  const AudioClip clip = decode_audio(make());
  EXPECT_EQ(clip.sample_rate, 16000);
  EXPECT_EQ(clip.source_sample_rate, GetParam().sample_rate);
  EXPECT_EQ(clip.source_channels, 2);
  // Within the codec's last frame (its encoder delay and padding are trimmed), plus the
  // resampler's rounding.
  const int frame = GetParam().frame * 16000 / GetParam().sample_rate;
  EXPECT_LE(std::abs(static_cast<long>(clip.size()) - static_cast<long>(original.size())), frame + 2)
      << clip.size() << " samples, the original " << original.size();
  EXPECT_GT(best_correlation(original.samples, clip.samples, frame), 0.9);
}

TEST_P(AudioFormatTest, ACopyCutShortIsRefusedNamingTheFile) {
  const fs::path whole = make();
  const fs::path cut = temp("cut_" + GetParam().file);
  testing::write_cut(whole, cut, 0.6);
  const std::string message = testing::error_about(cut, [&] { decode_audio(cut); });
  EXPECT_THAT(message, HasSubstr("truncated"));
  EXPECT_THAT(message, HasSubstr(cut.string()));
}

INSTANTIATE_TEST_SUITE_P(Formats, AudioFormatTest, ::testing::ValuesIn(kAudioFormats),
                         [](const ::testing::TestParamInfo<AudioFormat>& info) { return info.param.name; });

class RecordingTest : public testing::TempDirTest {};

TEST_F(RecordingTest, Mp4WithoutItsIndexIsRefusedNamingTheFile) {
  // FFmpeg writes the index (moov) last by default: a cut copy has none.
  ASSERT_TRUE(transcode(sample_video("bbie9s"), "-vn -c:a aac", temp("a.m4a")));
  testing::write_cut(temp("a.m4a"), temp("cut.m4a"), 0.6);
  EXPECT_THAT(testing::error_about(temp("cut.m4a"), [&] { decode_audio(temp("cut.m4a")); }),
              HasSubstr("not a media file FFmpeg can read"));
}

TEST_F(RecordingTest, AnImageHasNoSound) {
  ASSERT_TRUE(transcode(sample_video("bbie9s"), "-frames:v 1", temp("frame.png")));
  EXPECT_THAT(testing::error_about(temp("frame.png"), [&] { decode_audio(temp("frame.png")); }),
              HasSubstr("no audio stream"));
}

struct VideoFormat {
  std::string name;
  std::string file;
  std::string options;  // ffmpeg's, making one second of `file` from the embedded clip
  FrameRate rate;
  int width;
  int height;
};

void PrintTo(const VideoFormat& format, std::ostream* out) { *out << format.name; }

const VideoFormat kVideoFormats[] = {
    {"h264_720p_30", "720p.mp4", "-vf scale=1280:720 -r 30 -c:v libx264 -preset ultrafast", {30, 1}, 1280, 720},
    {"h264_1080p_ntsc",
     "1080p.mp4",
     "-vf scale=1920:1080 -r 30000/1001 -c:v libx264 -preset ultrafast",
     {30000, 1001},
     1920,
     1080},
    {"h264_portrait", "portrait.mp4", "-vf scale=720:1280 -r 30 -c:v libx264 -preset ultrafast", {30, 1}, 720, 1280},
    {"vp9_webm", "clip.webm", "-c:v libvpx-vp9 -deadline realtime -cpu-used 8 -b:v 300k", {25, 1}, 360, 288},
};

class VideoFormatTest : public testing::TempDirTest, public ::testing::WithParamInterface<VideoFormat> {};

double mean_level(const VideoFrame& frame) {
  return std::accumulate(frame.rgb.begin(), frame.rgb.end(), 0.0) / static_cast<double>(frame.rgb.size());
}

TEST_P(VideoFormatTest, FramesAtTheStreamsRateAndSize) {
  const VideoFormat& format = GetParam();
  const fs::path path = temp(format.file);
  ASSERT_TRUE(transcode(sample_video("bbie9s"), "-t 1 -an " + format.options, path));
  VideoDecoder decoder(path);
  EXPECT_EQ(decoder.frame_rate(), format.rate);
  EXPECT_EQ(decoder.width(), format.width);
  EXPECT_EQ(decoder.height(), format.height);

  VideoDecoder original(sample_video("bbie9s"));
  VideoFrame first_original;
  ASSERT_TRUE(original.next_frame(first_original));
  VideoFrame frame;
  std::int64_t count = 0;
  while (decoder.next_frame(frame)) {
    ASSERT_EQ(frame.index, count);
    ASSERT_NEAR(frame.time, format.rate.frame_time(count), 1e-9);
    ASSERT_EQ(frame.width, format.width);
    ASSERT_EQ(frame.height, format.height);
    if (count == 0) {
      EXPECT_NEAR(mean_level(frame), mean_level(first_original), 3.0);
    }
    ++count;
  }
  // The frames that start within the second.
  EXPECT_EQ(count, format.rate.frames_in(1.0));
}

INSTANTIATE_TEST_SUITE_P(Formats, VideoFormatTest, ::testing::ValuesIn(kVideoFormats),
                         [](const ::testing::TestParamInfo<VideoFormat>& info) { return info.param.name; });

double mean_difference(const std::vector<std::uint8_t>& a, const std::string& b) {
  if (a.size() != b.size()) return 255.0;
  double sum = 0;
  for (std::size_t i = 0; i < a.size(); ++i) sum += std::abs(static_cast<int>(a[i]) - static_cast<unsigned char>(b[i]));
  return sum / static_cast<double>(a.size());
}

class RotationTest : public testing::TempDirTest, public ::testing::WithParamInterface<int> {};

TEST_P(RotationTest, FramesComeOutAsFFmpegDisplaysThem) {
  // A phone held upright stores its picture landscape, turned a quarter, and a display matrix
  // saying how to turn it back. Here the stored picture is 288 x 216: a portrait crop of the
  // clip, turned; losslessly coded, so that the only difference can be the turn.
  ASSERT_TRUE(transcode(sample_video("bbie9s"), "-an -frames:v 3 -vf crop=216:288,transpose=cclock -c:v libx264 -qp 0",
                        temp("stored.mp4")));
  const int degrees = GetParam();
  ASSERT_TRUE(
      transcode(temp("stored.mp4"), "-c copy -metadata:s:v:0 rotate=" + std::to_string(degrees), temp("tagged.mp4")));
  const std::string shown = testing::ffmpeg_first_frame(temp("tagged.mp4"), temp("shown.rgb"));
  ASSERT_FALSE(shown.empty());

  VideoDecoder decoder(temp("tagged.mp4"));
  const bool sideways = degrees != 180;
  EXPECT_EQ(decoder.width(), sideways ? 216 : 288);
  EXPECT_EQ(decoder.height(), sideways ? 288 : 216);
  VideoFrame frame;
  ASSERT_TRUE(decoder.next_frame(frame));
  EXPECT_EQ(frame.width, decoder.width());
  EXPECT_EQ(frame.height, decoder.height());
  EXPECT_LT(mean_difference(frame.rgb, shown), 1.0);
}

INSTANTIATE_TEST_SUITE_P(QuarterTurns, RotationTest, ::testing::Values(90, 180, 270));

TEST_F(RecordingTest, PhonePortraitVideoComesOutUpright) {
  // The upright portrait crop, and that crop stored turned a quarter counterclockwise as a phone's
  // sensor records it. Which `rotate` tag the ffmpeg CLI writes as "turn it back clockwise" has
  // changed between its versions: the file is the one of the two that FFmpeg shows upright.
  ASSERT_TRUE(
      transcode(sample_video("bbie9s"), "-an -frames:v 1 -vf crop=216:288 -c:v libx264 -qp 0", temp("upright.mp4")));
  ASSERT_TRUE(transcode(temp("upright.mp4"), "-vf transpose=cclock -c:v libx264 -qp 0", temp("stored.mp4")));
  VideoFrame upright;
  ASSERT_TRUE(VideoDecoder(temp("upright.mp4")).next_frame(upright));
  const std::string upright_rgb(upright.rgb.begin(), upright.rgb.end());
  fs::path phone;
  for (const char* degrees : {"90", "270"}) {
    const fs::path tagged = temp(std::string("rotate") + degrees + ".mp4");
    ASSERT_TRUE(transcode(temp("stored.mp4"), std::string("-c copy -metadata:s:v:0 rotate=") + degrees, tagged));
    const std::string shown = testing::ffmpeg_first_frame(tagged, temp("shown.rgb"));
    if (shown.size() == upright_rgb.size() && mean_difference(upright.rgb, shown) < 1.0) phone = tagged;
  }
  ASSERT_FALSE(phone.empty()) << "FFmpeg shows neither file upright";
  VideoFrame frame;
  ASSERT_TRUE(VideoDecoder(phone).next_frame(frame));
  ASSERT_EQ(frame.width, 216);
  ASSERT_EQ(frame.height, 288);
  EXPECT_LT(mean_difference(frame.rgb, upright_rgb), 1.0);
}

TEST_F(RecordingTest, VariableFrameRateFramesShowTheirTimes) {
  // 50 frames a second whose grey level counts them; the camera keeps three of every five (0, 1
  // and 3), so frames come 20 and 40 ms apart, 30 a second on average. The nominal rate is that
  // of the timestamps' grid, 50: the gaps are filled by repeating the frame before.
  ASSERT_TRUE(testing::run_ffmpeg(
      "-f lavfi -i \"color=black:size=64x48:rate=50:duration=1,format=yuv420p,geq=lum='16+2*N':cb=128:cr=128,"
      "select='not(eq(mod(n\\,5)\\,2))*not(eq(mod(n\\,5)\\,4))'\" -fps_mode vfr -c:v libx264 -qp 0 " +
      temp("vfr.mp4").string()));
  VideoDecoder decoder(temp("vfr.mp4"));
  const FrameRate rate = decoder.frame_rate();
  EXPECT_EQ(rate, (FrameRate{50, 1}));

  std::vector<int> kept;
  for (int n = 0; n < 50; ++n) {
    if (n % 5 != 2 && n % 5 != 4) kept.push_back(n);
  }
  VideoFrame frame;
  std::int64_t count = 0;
  while (decoder.next_frame(frame)) {
    ASSERT_EQ(frame.index, count);
    ASSERT_NEAR(frame.time, rate.frame_time(count), 1e-9);
    // Which source frame this is, from its grey level (limited-range luma, 16 + 2n).
    const int shown = static_cast<int>(std::lround(frame.pixel(32, 24)[0] * 219.0 / 255.0 / 2.0));
    // The latest kept frame whose time is nearest this frame or an earlier one, as FFmpeg's fps
    // filter picks it: never more than one frame away from the frame's time.
    int expected = kept.front();
    for (int n : kept) {
      if (std::llround(n / 50.0 * rate.value()) <= count) expected = n;
    }
    ASSERT_EQ(shown, expected) << "frame " << count;
    ASSERT_LE(std::abs(shown / 50.0 - frame.time), rate.frame_duration() + 1e-9) << "frame " << count;
    ++count;
  }
  EXPECT_EQ(count, std::llround(kept.back() / 50.0 * rate.value()) + 1);
}

}  // namespace
}  // namespace lipmotion::media
