// What users bring from phones, webcams and browsers: every audio format decodes to the sound of
// the original, and a copy of each cut short is still refused. All made at test time from the
// embedded clip by the ffmpeg CLI.
#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <numeric>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "core/error.hpp"
#include "media/audio_decoder.hpp"
#include "media_test_files.hpp"
#include "support/test_support.hpp"

namespace lipmotion {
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

}  // namespace
}  // namespace lipmotion
