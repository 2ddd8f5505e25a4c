#include "media/audio_decoder.hpp"

#include <cmath>
#include <numeric>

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
using testing::write_pcm_wav;

class AudioDecoderTest : public testing::TempDirTest {};

std::string decode_error(const std::filesystem::path& path) {
  return testing::error_about(path, [&] { decode_audio(path); });
}

std::vector<std::int16_t> ramp(int count, int step) {
  std::vector<std::int16_t> samples(static_cast<std::size_t>(count));
  for (int i = 0; i < count; ++i)
    samples[static_cast<std::size_t>(i)] = static_cast<std::int16_t>((i * step) % 30000 - 15000);
  return samples;
}

TEST_F(AudioDecoderTest, GridClipIsMonoAt16kHzWithTheStreamsLength) {
  const AudioClip clip = decode_audio(sample_video("bbie9s"));
  EXPECT_EQ(clip.sample_rate, 16000);
  EXPECT_EQ(clip.source_sample_rate, 44100);
  EXPECT_EQ(clip.source_channels, 2);
  EXPECT_DOUBLE_EQ(clip.start_time, 0.0);
  // The MP2 stream holds 114 frames of 1152 samples at 44.1 kHz.
  EXPECT_NEAR(clip.duration(), 114 * 1152 / 44100.0, 1.0 / 16000);
  double energy = 0;
  for (float s : clip.samples) {
    ASSERT_EQ(s, std::nearbyint(s));
    ASSERT_GE(s, -32768.0f);
    ASSERT_LE(s, 32767.0f);
    energy += static_cast<double>(s) * s;
  }
  EXPECT_GT(std::sqrt(energy / clip.size()), 100.0);  // speech, not silence
}

TEST_F(AudioDecoderTest, MonoWavAtTheAnalysisRateKeepsItsExactSamples) {
  const auto samples = ramp(8000, 37);
  write_pcm_wav(temp("ramp.wav"), 16000, 1, samples);
  const AudioClip clip = decode_audio(temp("ramp.wav"));
  ASSERT_EQ(clip.size(), samples.size());
  for (std::size_t i = 0; i < samples.size(); ++i) ASSERT_EQ(clip.samples[i], samples[i]) << i;
}

TEST_F(AudioDecoderTest, StereoIsDownmixedToTheMeanOfItsChannels) {
  std::vector<std::int16_t> interleaved;
  for (int i = 0; i < 4000; ++i) {
    interleaved.push_back(1000);
    interleaved.push_back(-3000);
  }
  write_pcm_wav(temp("stereo.wav"), 16000, 2, interleaved);
  const AudioClip clip = decode_audio(temp("stereo.wav"));
  ASSERT_EQ(clip.size(), 4000u);
  EXPECT_EQ(clip.source_channels, 2);
  for (float s : clip.samples) ASSERT_EQ(s, -1000.0f);
}

TEST_F(AudioDecoderTest, ResamplesAToneKeepingItsFrequencyAndLevel) {
  // 441 Hz at half scale, 44.1 kHz stereo, 1 s: at 16 kHz, 16000 samples of the same tone.
  ASSERT_TRUE(run_ffmpeg(
      "-f lavfi -i \"sine=frequency=441:sample_rate=44100:duration=1\" -af \"volume=0.5,pan=stereo|c0=c0|c1=c0\" " +
      temp("tone.wav").string()));
  const AudioClip clip = decode_audio(temp("tone.wav"));
  EXPECT_EQ(clip.source_sample_rate, 44100);
  EXPECT_NEAR(static_cast<double>(clip.size()), 16000.0, 2.0);
  // ffmpeg's sine source has amplitude 1/8 of full scale; volume=0.5 halves it.
  const double rms =
      std::sqrt(std::inner_product(clip.samples.begin(), clip.samples.end(), clip.samples.begin(), 0.0) / clip.size());
  EXPECT_NEAR(rms, 32768.0 / 16 / std::sqrt(2.0), 30.0);
  int crossings = 0;
  for (std::size_t i = 1; i < clip.size(); ++i) crossings += (clip.samples[i - 1] < 0) != (clip.samples[i] < 0);
  EXPECT_NEAR(crossings / 2.0, 441.0, 2.0);
}

TEST_F(AudioDecoderTest, FlacDecodesLosslessly) {
  const auto samples = ramp(12000, 53);
  write_pcm_wav(temp("ramp.wav"), 16000, 1, samples);
  ASSERT_TRUE(run_ffmpeg("-i " + temp("ramp.wav").string() + " " + temp("ramp.flac").string()));
  const AudioClip clip = decode_audio(temp("ramp.flac"));
  ASSERT_EQ(clip.size(), samples.size());
  for (std::size_t i = 0; i < samples.size(); ++i) ASSERT_EQ(clip.samples[i], samples[i]) << i;
}

TEST_F(AudioDecoderTest, WavWithZeroSamples) {
  write_pcm_wav(temp("zero.wav"), 16000, 1, {});
  EXPECT_THAT(decode_error(temp("zero.wav")), HasSubstr("no audio samples"));
}

TEST_F(AudioDecoderTest, WavCutShorterThanItsHeaderSays) {
  write_pcm_wav(temp("cut.wav"), 16000, 1, ramp(8000, 11), 16000);
  EXPECT_THAT(decode_error(temp("cut.wav")), HasSubstr("truncated"));
}

TEST_F(AudioDecoderTest, FlacCutShorterThanItsHeaderSays) {
  write_pcm_wav(temp("ramp.wav"), 16000, 1, ramp(32000, 53));
  ASSERT_TRUE(run_ffmpeg("-i " + temp("ramp.wav").string() + " " + temp("ramp.flac").string()));
  testing::write_prefix(temp("ramp.flac"), temp("cut.flac"), std::filesystem::file_size(temp("ramp.flac")) / 2);
  EXPECT_THAT(decode_error(temp("cut.flac")), HasSubstr("truncated"));
}

TEST_F(AudioDecoderTest, MpgCutBeforeItsAudioBegins) {
  testing::write_prefix(sample_video("bbie9s"), temp("cut.mpg"), 3000);
  EXPECT_THAT(decode_error(temp("cut.mpg")), HasSubstr("no audio stream"));
}

TEST_F(AudioDecoderTest, VideoWithoutSound) {
  ASSERT_TRUE(run_ffmpeg("-i " + sample_video("bbie9s").string() + " -an -c:v copy " + temp("silent.mpg").string()));
  EXPECT_THAT(decode_error(temp("silent.mpg")), HasSubstr("no audio stream"));
}

TEST_F(AudioDecoderTest, RejectsANonPositiveRate) { EXPECT_THROW(decode_audio(sample_video("bbie9s"), 0), UsageError); }

}  // namespace
}  // namespace lipmotion::media
