// Golden test against SPTK's mfcc, run exactly as docs/FORMATS.md ("MFCC features") shows, on embedded GRID
// clips decoded by our own decoder: every coefficient of every frame within kTolerance, HTK's frame count.
#include <cstdint>
#include <cstdlib>
#include <fstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "audio/mfcc.hpp"
#include "media/audio_decoder.hpp"
#include "support/test_support.hpp"

namespace lipmotion::audio {
namespace {

// SPTK writes float32 and sums in another order: the two agree to a few float32 roundings of the
// coefficients' magnitude. The bound sits near the largest difference measured over the 30 embedded
// clips (docs/PERFORMANCE.md, "MFCC"), so that a change to the definition cannot pass.
constexpr double kTolerance = 1e-3;

class SptkGoldenTest : public testing::TempDirTest, public ::testing::WithParamInterface<std::string> {};

TEST_P(SptkGoldenTest, EveryCoefficientOfEveryFrameAgrees) {
  if (std::system("command -v sptk > /dev/null 2>&1") != 0)
    GTEST_SKIP() << "SPTK is not installed (Debian package sptk)";
  const media::AudioClip clip = media::decode_audio(testing::sample_video(GetParam()));
  {
    std::ofstream raw(temp("in16k.raw"), std::ios::binary);
    for (float sample : clip.samples) {
      const auto value = static_cast<std::int16_t>(sample);
      raw.write(reinterpret_cast<const char*>(&value), sizeof value);
    }
  }
  const std::string command = "cd '" + temp_dir().string() +
                              "' && sptk x2x +sf in16k.raw | sptk frame -l 400 -p 160 -n | "
                              "sptk mfcc -l 400 -L 512 -m 12 -n 26 -s 16 -a 0.97 -c 22 -w 0 -0 > sptk.mfcc";
  ASSERT_EQ(std::system(command.c_str()), 0) << command;
  std::vector<float> reference;
  {
    std::ifstream in(temp("sptk.mfcc"), std::ios::binary);
    float value = 0;
    while (in.read(reinterpret_cast<char*>(&value), sizeof value)) reference.push_back(value);
  }
  ASSERT_EQ(reference.size() % 13, 0u);

  const FeatureMatrix ours = compute_mfcc(clip, MfccOptions{});
  const auto htk_frames = static_cast<Eigen::Index>((clip.size() - 400) / 160 + 1);
  ASSERT_EQ(ours.rows(), htk_frames);
  ASSERT_EQ(ours.cols(), 13);
  // SPTK pads the end and so emits a frame or two more.
  ASSERT_GE(static_cast<Eigen::Index>(reference.size() / 13), htk_frames);
  ASSERT_LE(static_cast<Eigen::Index>(reference.size() / 13), htk_frames + 3);
  double worst = 0;
  for (Eigen::Index t = 0; t < htk_frames; ++t) {
    for (Eigen::Index j = 0; j < 13; ++j) {
      const double difference = std::abs(ours(t, j) - reference[static_cast<std::size_t>(t * 13 + j)]);
      worst = std::max(worst, difference);
      ASSERT_LT(difference, kTolerance) << "frame " << t << ", column " << j;
    }
  }
  RecordProperty("largest_difference", std::to_string(worst));
}

INSTANTIATE_TEST_SUITE_P(EmbeddedClips, SptkGoldenTest, ::testing::Values("bbie9s", "bbir7s", "bbwg2p"));

}  // namespace
}  // namespace lipmotion::audio
