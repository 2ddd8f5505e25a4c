#include "synth/wav_file.hpp"

#include <fstream>
#include <sstream>

#include <gtest/gtest.h>

#include "core/atomic_file.hpp"
#include "media/audio_decoder.hpp"
#include "support/test_support.hpp"

namespace lipmotion::synth {
namespace {

using WavFileTest = testing::TempDirTest;

std::uint32_t u32_at(const std::string& s, std::size_t at) {
  return static_cast<std::uint32_t>(static_cast<unsigned char>(s[at])) |
         static_cast<std::uint32_t>(static_cast<unsigned char>(s[at + 1])) << 8 |
         static_cast<std::uint32_t>(static_cast<unsigned char>(s[at + 2])) << 16 |
         static_cast<std::uint32_t>(static_cast<unsigned char>(s[at + 3])) << 24;
}

TEST_F(WavFileTest, HeaderIsCanonicalPcm) {
  std::ostringstream out;
  const std::vector<std::int16_t> samples{0, 1, -1, 32767, -32768};
  write_wav(out, samples, 22050);
  const std::string bytes = out.str();
  ASSERT_EQ(bytes.size(), 44u + 10u);
  EXPECT_EQ(bytes.substr(0, 4), "RIFF");
  EXPECT_EQ(u32_at(bytes, 4), 36u + 10u);
  EXPECT_EQ(bytes.substr(8, 8), "WAVEfmt ");
  EXPECT_EQ(u32_at(bytes, 16), 16u);
  EXPECT_EQ(u32_at(bytes, 20), 1u | 1u << 16);  // PCM, mono
  EXPECT_EQ(u32_at(bytes, 24), 22050u);
  EXPECT_EQ(u32_at(bytes, 28), 44100u);          // bytes per second
  EXPECT_EQ(u32_at(bytes, 32), 2u | 16u << 16);  // block align, bits
  EXPECT_EQ(bytes.substr(36, 4), "data");
  EXPECT_EQ(u32_at(bytes, 40), 10u);
  EXPECT_EQ(static_cast<unsigned char>(bytes[50]), 0xFF);  // 32767 little-endian
  EXPECT_EQ(static_cast<unsigned char>(bytes[51]), 0x7F);
}

TEST_F(WavFileTest, FfmpegReadsTheSamplesBack) {
  std::vector<std::int16_t> samples(22050);
  for (std::size_t i = 0; i < samples.size(); ++i) samples[i] = static_cast<std::int16_t>((i * 37) % 20000 - 10000);
  write_atomically(
      temp("tone.wav"), [&](std::ostream& out) { write_wav(out, samples, 22050); }, true);
  const media::AudioClip clip = media::decode_audio(temp("tone.wav"), 22050);
  EXPECT_EQ(clip.source_sample_rate, 22050);
  EXPECT_EQ(clip.source_channels, 1);
  ASSERT_EQ(clip.samples.size(), samples.size());
  for (std::size_t i = 0; i < samples.size(); ++i) ASSERT_EQ(clip.samples[i], samples[i]) << i;
}

}  // namespace
}  // namespace lipmotion::synth
