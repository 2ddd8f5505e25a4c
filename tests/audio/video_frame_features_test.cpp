// The audio features per video frame against their definition (audio/video_frame_features.hpp):
// each video frame averages HTK's MFCC_E statics of the 10 ms frames starting within it, minus
// their utterance mean, then HTK's deltas over ±2 video frames; frames past the audio repeat its
// last frame; digital silence is floored; the rate and lengths are checked.
#include "audio/video_frame_features.hpp"

#include <cmath>
#include <numbers>
#include <random>

#include <gtest/gtest.h>

#include "audio/mfcc.hpp"
#include "core/error.hpp"

namespace lipmotion::audio {
namespace {

// Noise, loud in its second half: something with a spectrum and an energy that changes.
media::AudioClip clip(std::size_t samples, double quiet_share = 0.0) {
  media::AudioClip c;
  c.sample_rate = kVideoFrameFeatureSampleRate;
  std::mt19937 rng(7);
  std::normal_distribution<float> normal(0.0f, 1.0f);
  c.samples.resize(samples);
  for (std::size_t t = 0; t < samples; ++t) {
    const double amplitude = t < samples / 2 ? 300.0 : 3000.0;
    c.samples[t] = static_cast<double>(t) < quiet_share * static_cast<double>(samples)
                       ? 0.0f
                       : std::round(static_cast<float>(amplitude) * normal(rng));
  }
  return c;
}

FeatureMatrix statics(const media::AudioClip& c) {
  MfccOptions options;
  options.set("TARGETKIND", "MFCC_E");
  options.validate();
  return compute_mfcc(c, options, 1);
}

TEST(VideoFrameFeatures, AverageTheStaticsOfTheFramesStartingWithinEachVideoFrame) {
  const media::AudioClip c = clip(16000 * 2);  // 2 s: 50 video frames at 25 fps
  const FeatureMatrix f = video_frame_features(c, FrameRate{25, 1}, 50);
  ASSERT_EQ(f.rows(), 50);
  ASSERT_EQ(f.cols(), kVideoFrameFeatureCount);
  const FeatureMatrix m = statics(c);
  ASSERT_EQ(m.cols(), kVideoFrameFeatureCount / 2);
  // Frame t takes 10 ms frames 4t … 4t + 3 (the last video frames the last ones there are).
  FeatureMatrix expected(50, m.cols());
  for (Eigen::Index t = 0; t < 50; ++t) {
    expected.row(t).setZero();
    for (Eigen::Index j = 4 * t; j < 4 * t + 4; ++j) expected.row(t) += m.row(std::min(j, m.rows() - 1));
    expected.row(t) /= 4.0;
  }
  expected.rowwise() -= expected.colwise().mean();
  EXPECT_LT((f.leftCols(m.cols()) - expected).cwiseAbs().maxCoeff(), 1e-9);
  EXPECT_LT((f.rightCols(m.cols()) - regression_deltas(expected, 2)).cwiseAbs().maxCoeff(), 1e-9);
  // The energy (the last static) rises where the noise gets loud, and its delta peaks there.
  const Eigen::Index energy = m.cols() - 1;
  EXPECT_GT(f(40, energy) - f(10, energy), 3.0);
  Eigen::Index peak = 0;
  f.col(f.cols() - 1).maxCoeff(&peak);
  EXPECT_NEAR(static_cast<double>(peak), 25.0, 2.0);
}

TEST(VideoFrameFeatures, OtherFrameRatesDealEveryAudioFrameOnce) {
  const media::AudioClip c = clip(16000);
  // 30000/1001 fps: 3.336… audio frames a video frame, so 3 or 4 each; 200 fps: some hold none
  // and take the frame before.
  for (const FrameRate fps : {FrameRate{30000, 1001}, FrameRate{200, 1}}) {
    const auto frames = static_cast<std::size_t>(fps.frames_in(1.0));
    const FeatureMatrix f = video_frame_features(c, fps, frames);
    EXPECT_EQ(static_cast<std::size_t>(f.rows()), frames);
    EXPECT_TRUE(f.allFinite());
    EXPECT_LT(f.leftCols(13).colwise().mean().cwiseAbs().maxCoeff(), 1e-9);
  }
}

TEST(VideoFrameFeatures, FramesPastTheAudioRepeatItsLastAndSilenceIsFloored) {
  const media::AudioClip c = clip(16000, 0.3);  // digital silence for its first 0.3 s
  const FeatureMatrix f = video_frame_features(c, FrameRate{25, 1}, 40);  // 1.6 s of track for 1 s of sound
  ASSERT_TRUE(f.allFinite());
  EXPECT_EQ(f.row(30), f.row(39));
  // Silence reads as quiet, a few units of log energy below the sound, not 1e10.
  EXPECT_LT(f(2, 12), f(20, 12));
  EXPECT_GT(f(2, 12), f(20, 12) - 20.0);
}

TEST(VideoFrameFeatures, RefusesWhatItCannotDefine) {
  EXPECT_THROW(video_frame_features(clip(16000), FrameRate{25, 1}, 0), Error);
  EXPECT_THROW(video_frame_features(clip(100), FrameRate{25, 1}, 10), Error);  // shorter than a window
  media::AudioClip other = clip(16000);
  other.sample_rate = 48000;
  EXPECT_THROW(video_frame_features(other, FrameRate{25, 1}, 10), Error);
}

}  // namespace
}  // namespace lipmotion::audio
