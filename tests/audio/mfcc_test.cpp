#include "audio/mfcc.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <random>

#include <gtest/gtest.h>

#include "core/error.hpp"

namespace lipmotion::audio {
namespace {

std::vector<float> tone(double hz, double amplitude, std::size_t count, int rate = 16000) {
  std::vector<float> x(count);
  for (std::size_t t = 0; t < count; ++t) {
    x[t] = static_cast<float>(
        std::round(amplitude * std::sin(2.0 * std::numbers::pi * hz * static_cast<double>(t) / rate)));
  }
  return x;
}

std::vector<float> noise(std::size_t count, unsigned seed) {
  std::mt19937 generator(seed);
  std::normal_distribution<float> sample(0.0f, 3000.0f);
  std::vector<float> x(count);
  for (float& v : x) v = std::round(sample(generator));
  return x;
}

// Largest |a - b| over all entries. (A plain loop: Eigen's vectorised reductions trip GCC 12's
// -Wmaybe-uninitialized under AVX-512.)
double largest_difference(const FeatureMatrix& a, const FeatureMatrix& b) {
  EXPECT_EQ(a.rows(), b.rows());
  EXPECT_EQ(a.cols(), b.cols());
  double largest = 0;
  for (Eigen::Index i = 0; i < a.size(); ++i) largest = std::max(largest, std::abs(a.data()[i] - b.data()[i]));
  return largest;
}

MfccOptions with_kind(const char* kind) {
  MfccOptions options;
  options.target_kind = ParameterKind::parse(kind);
  return options;
}

TEST(Mfcc, HtkFrameCountAndLayout) {
  const MfccExtractor extractor(MfccOptions{});
  EXPECT_EQ(extractor.window_samples(), 400);
  EXPECT_EQ(extractor.shift_samples(), 160);
  EXPECT_EQ(extractor.fft_size(), 512);
  EXPECT_EQ(extractor.frame_count(399), 0);
  EXPECT_EQ(extractor.frame_count(400), 1);
  EXPECT_EQ(extractor.frame_count(559), 1);
  EXPECT_EQ(extractor.frame_count(560), 2);
  EXPECT_EQ(extractor.frame_count(47648), (47648 - 400) / 160 + 1);
  const FeatureMatrix features = extractor.compute(noise(16000, 1));
  EXPECT_EQ(features.rows(), (16000 - 400) / 160 + 1);
  EXPECT_EQ(features.cols(), 13);
  EXPECT_EQ(mfcc_column_names(MfccOptions{}).back(), "c0");
}

TEST(Mfcc, AudioShorterThanOneWindowIsAnError) {
  EXPECT_THROW(compute_mfcc(std::vector<float>(399, 1.0f), MfccOptions{}), Error);
}

TEST(Mfcc, ClipAtAnotherRateIsAnError) {
  media::AudioClip clip;
  clip.sample_rate = 8000;
  clip.samples.assign(8000, 0.0f);
  EXPECT_THROW(compute_mfcc(clip, MfccOptions{}), Error);
}

TEST(Mfcc, PureToneFillsTheFilterCentredNearIt) {
  const MfccExtractor extractor(MfccOptions{});
  const std::vector<double> centres = extractor.filter_centres();
  ASSERT_EQ(centres.size(), 26u);
  // A tone at a filter's centre peaks in that filter, at the top of its triangle.
  for (std::size_t channel : {2u, 8u, 15u, 24u}) {
    const std::vector<double> fbank = extractor.log_filterbank(tone(centres[channel], 8000, 400));
    const auto peak = std::max_element(fbank.begin(), fbank.end()) - fbank.begin();
    EXPECT_EQ(peak, static_cast<std::ptrdiff_t>(channel)) << centres[channel] << " Hz";
  }
}

TEST(Mfcc, FilterCentresAreEvenlySpacedInHtkMel) {
  MfccOptions options;
  options.lo_freq = 300;
  options.hi_freq = 3400;
  const std::vector<double> centres = MfccExtractor(options).filter_centres();
  const auto mel = [](double hz) { return 1127.0 * std::log(1.0 + hz / 700.0); };
  const double step = (mel(3400) - mel(300)) / 27;
  for (std::size_t c = 0; c < centres.size(); ++c) EXPECT_NEAR(mel(centres[c]), mel(300) + (c + 1) * step, 1e-9);
}

TEST(Mfcc, C0IsTheScaledSumOfTheLogFilterbank) {
  const MfccExtractor extractor(MfccOptions{});
  const std::vector<float> x = noise(400, 2);
  const std::vector<double> fbank = extractor.log_filterbank(x);
  double sum = 0;
  for (double v : fbank) sum += v;
  const FeatureMatrix features = extractor.compute(x);
  EXPECT_NEAR(features(0, 12), std::sqrt(2.0 / 26) * sum, 1e-9);
}

TEST(Mfcc, SilenceHitsTheLogFloor) {
  // Every filter output is below 1.0, so every log is 0 and so is every cepstrum.
  const FeatureMatrix features = compute_mfcc(std::vector<float>(1600, 0.0f), MfccOptions{});
  EXPECT_EQ(largest_difference(features, FeatureMatrix::Zero(features.rows(), features.cols())), 0.0);
}

TEST(Mfcc, RawEnergyIsTheLogSumOfSquaresBeforePreemphasis) {
  const FeatureMatrix features = compute_mfcc(std::vector<float>(2000, 1000.0f), with_kind("MFCC_E"));
  ASSERT_EQ(features.cols(), 13);
  for (Eigen::Index t = 0; t < features.rows(); ++t) EXPECT_NEAR(features(t, 12), std::log(400 * 1e6), 1e-9);
}

TEST(Mfcc, WindowedEnergyWithoutRawEnergy) {
  MfccOptions options = with_kind("MFCC_E");
  options.raw_energy = false;
  // A constant 1000 pre-emphasised HTK-style is 30 everywhere (the first sample times 1 - 0.97).
  double expected = 0;
  for (int i = 0; i < 400; ++i) {
    const double w = 0.54 - 0.46 * std::cos(2 * std::numbers::pi * i / 399);
    expected += (30 * w) * (30 * w);
  }
  const FeatureMatrix features = compute_mfcc(std::vector<float>(400, 1000.0f), options);
  EXPECT_NEAR(features(0, 12), std::log(expected), 1e-4);
}

TEST(Mfcc, EnergyNormalisationFloorsAndScales) {
  std::vector<float> x(4000, 1000.0f);
  std::fill(x.begin() + 2000, x.end(), 10.0f);
  MfccOptions options = with_kind("MFCC_E");
  options.normalise_energy = true;
  options.silence_floor = 10.0;  // dB: the quiet part (40 dB down) is floored
  const FeatureMatrix features = compute_mfcc(x, options);
  EXPECT_NEAR(features(0, 12), 1.0, 1e-12);
  EXPECT_NEAR(features(features.rows() - 1, 12), 1.0 - std::log(10.0) * 0.1, 1e-9);
  options.silence_floor = 50.0;  // not floored: 1 - (log(1e6) - log(1e2)) * 0.1
  const FeatureMatrix unfloored = compute_mfcc(x, options);
  EXPECT_NEAR(unfloored(unfloored.rows() - 1, 12), 1.0 - std::log(1e4) * 0.1, 1e-9);
}

TEST(Mfcc, DeltasOfALinearRampAreItsSlopeAwayFromTheEdges) {
  FeatureMatrix ramp(10, 2);
  for (int t = 0; t < 10; ++t) ramp.row(t) << 3.0 * t + 1.0, -2.0 * t;
  const FeatureMatrix d = regression_deltas(ramp, 2);
  for (int t = 2; t < 8; ++t) {
    EXPECT_NEAR(d(t, 0), 3.0, 1e-12);
    EXPECT_NEAR(d(t, 1), -2.0, 1e-12);
  }
  // Edge frames replicated: d_0 = (1 (x1 - x0) + 2 (x2 - x0)) / 10, d_1 = (1 (x2 - x0) + 2 (x3 - x0)) / 10.
  EXPECT_NEAR(d(0, 0), 1.5, 1e-12);
  EXPECT_NEAR(d(1, 0), 2.4, 1e-12);
  EXPECT_NEAR(d(9, 0), 1.5, 1e-12);
  EXPECT_NEAR(d(8, 0), 2.4, 1e-12);
  const FeatureMatrix a = regression_deltas(d, 2);
  for (int t = 4; t < 6; ++t) EXPECT_NEAR(a(t, 0), 0.0, 1e-12);
}

TEST(Mfcc, DeltaAndAccelerationBlocksFollowTheStatics) {
  MfccOptions options = with_kind("MFCC_E_0_D_A");
  options.delta_window = 3;
  options.acc_window = 1;
  const FeatureMatrix features = compute_mfcc(noise(8000, 3), options);
  ASSERT_EQ(features.cols(), 42);
  const FeatureMatrix statics = features.leftCols(14);
  const FeatureMatrix deltas = regression_deltas(statics, 3);
  EXPECT_LT(largest_difference(features.middleCols(14, 14), deltas), 1e-12);
  EXPECT_LT(largest_difference(features.middleCols(28, 14), regression_deltas(deltas, 1)), 1e-12);
  const std::vector<std::string> names = mfcc_column_names(options);
  ASSERT_EQ(names.size(), 42u);
  EXPECT_EQ(names[12], "c0");
  EXPECT_EQ(names[13], "e");
  EXPECT_EQ(names[14], "d_c1");
  EXPECT_EQ(names[41], "a_e");
}

TEST(Mfcc, ZeroMeanRemovesTheCepstralMeanButNotTheEnergy) {
  const std::vector<float> x = noise(8000, 4);
  const FeatureMatrix plain = compute_mfcc(x, with_kind("MFCC_0_E"));
  const FeatureMatrix centred = compute_mfcc(x, with_kind("MFCC_0_E_Z"));
  const Eigen::RowVectorXd means = centred.colwise().mean();
  for (int j = 0; j < 13; ++j) EXPECT_NEAR(means[j], 0.0, 1e-9) << j;
  // The same shift in every frame.
  for (Eigen::Index t = 1; t < centred.rows(); ++t) {
    EXPECT_NEAR(centred(t, 3) - plain(t, 3), centred(0, 3) - plain(0, 3), 1e-9);
  }
  EXPECT_EQ(centred.col(13), plain.col(13));
}

TEST(Mfcc, ZeroMeanSourceIgnoresADcOffset) {
  std::vector<float> x = noise(4000, 5);
  std::vector<float> shifted = x;
  for (float& v : shifted) v += 2000.0f;
  MfccOptions options;
  options.zero_mean_source = true;
  const FeatureMatrix a = compute_mfcc(x, options);
  const FeatureMatrix b = compute_mfcc(shifted, options);
  EXPECT_LT(largest_difference(a, b), 1e-3);
  options.zero_mean_source = false;
  EXPECT_GT(largest_difference(compute_mfcc(x, options), compute_mfcc(shifted, options)), 0.1);
}

TEST(Mfcc, DitherGivesDigitalSilenceAFiniteEnergy) {
  // Without dither an all-zero frame's log energy is HTK's LZERO (-1e10), and its deltas beside
  // speech are of that order; with one unit of dither it is the log of the noise's energy,
  // about log(400 samples x 1/3) = 4.9.
  std::vector<float> x(16000, 0.0f);
  const std::vector<float> speech = noise(8000, 3);
  x.insert(x.end(), speech.begin(), speech.end());
  MfccOptions options = with_kind("MFCC_E_D_A");
  EXPECT_EQ(compute_mfcc(x, options)(0, 12), -1.0e10);
  options.add_dither = 1.0;
  const MfccExtractor extractor(options);
  const FeatureMatrix dithered = extractor.compute(x, 1);
  EXPECT_NEAR(dithered(0, 12), std::log(400.0 / 3.0), 0.2);
  EXPECT_LT(dithered.cwiseAbs().maxCoeff(), 100.0);
  // The noise is a function of the sample index: threads and repeated runs agree exactly, and the
  // speech frames hardly change (their energy is 10^7 times the noise's).
  EXPECT_EQ(dithered, extractor.compute(x, 2));
  const FeatureMatrix plain = compute_mfcc(x, with_kind("MFCC_E_D_A"));
  const Eigen::Index last = plain.rows() - 3;
  EXPECT_NEAR(dithered(last, 12), plain(last, 12), 1e-4);
  EXPECT_NEAR(dithered(last, 0), plain(last, 0), 1e-3);
}

TEST(Mfcc, DigitalSilenceIsEveryFrameWhoseWindowHoldsOnlyZeros) {
  // 1 s of zeros (frames 0 ... 97 lie inside it; 98 and 99 reach the noise), 0.5 s of noise,
  // 0.2 s of zeros (frames 150 ... 167 lie inside), then noise again.
  std::vector<float> x(16000, 0.0f);
  const std::vector<float> a = noise(8000, 7), b = noise(8000, 8);
  x.insert(x.end(), a.begin(), a.end());
  x.insert(x.end(), 3200, 0.0f);
  x.insert(x.end(), b.begin(), b.end());
  const MfccExtractor extractor(with_kind("MFCC_E_D_A_Z"));
  const std::vector<bool> silent = extractor.digital_silence(x);
  ASSERT_EQ(static_cast<Eigen::Index>(silent.size()), extractor.frame_count(x.size()));
  for (std::size_t t = 0; t < silent.size(); ++t) {
    const bool expected = t <= 97 || (t >= 150 && t <= 167);
    EXPECT_EQ(silent[t], expected) << "frame " << t;
  }
  MfccOptions dithered = with_kind("MFCC_E_D_A_Z");
  dithered.add_dither = 1.0;
  const std::vector<bool> none = MfccExtractor(dithered).digital_silence(x);
  EXPECT_EQ(std::count(none.begin(), none.end(), true), 0);
}

TEST(Mfcc, DigitalSilenceDoesNotReachTheFramesWithSound) {
  // The same noise with 1 s of zeros before it (100 frames exactly) and 0.3 s inside: the frames
  // with sound get the features they have without the zeros: the deltas and accelerations of
  // each run of sound from that run alone (frames more than 4 from its edges exactly the same),
  // the cepstral mean from the frames with sound only.
  const std::vector<float> speech = noise(24000, 9);
  std::vector<float> padded(16000, 0.0f);
  padded.insert(padded.end(), speech.begin(), speech.end());
  const MfccExtractor plain(with_kind("MFCC_E_D_A"));
  const FeatureMatrix reference = plain.compute(speech);
  const FeatureMatrix moved = plain.compute(padded);
  ASSERT_EQ(moved.rows(), reference.rows() + 100);
  EXPECT_EQ(moved(0, 12), -1.0e10);  // HTK's LZERO, kept for the silent frames themselves
  EXPECT_EQ(moved.bottomRows(reference.rows() - 4), reference.bottomRows(reference.rows() - 4));
  EXPECT_LT(moved.bottomRows(reference.rows()).cwiseAbs().maxCoeff(), 1e3);  // no LZERO in the deltas

  // A gap of zeros inside the sound: the frames with sound stay finite, and the frames far from
  // it are as without it.
  std::vector<float> gapped = speech;
  gapped.insert(gapped.begin() + 12000, 4800, 0.0f);
  const FeatureMatrix with_gap = plain.compute(gapped);
  const std::vector<bool> silent = plain.digital_silence(gapped);
  for (Eigen::Index t = 0; t < with_gap.rows(); ++t) {
    if (!silent[static_cast<std::size_t>(t)]) {
      EXPECT_LT(with_gap.row(t).cwiseAbs().maxCoeff(), 1e3) << "frame " << t;
    }
  }
  EXPECT_EQ(with_gap.topRows(60), reference.topRows(60));

  // _Z: the mean over the frames with sound is removed, the zeros' floors do not pull it.
  const MfccExtractor centred(with_kind("MFCC_E_D_A_Z"));
  const FeatureMatrix z = centred.compute(padded);
  const std::vector<bool> padded_silent = centred.digital_silence(padded);
  Eigen::RowVectorXd mean = Eigen::RowVectorXd::Zero(13);
  int sound = 0;
  for (Eigen::Index t = 0; t < z.rows(); ++t)
    if (!padded_silent[static_cast<std::size_t>(t)]) mean += z.row(t).head(13), ++sound;
  mean /= sound;
  for (int j = 0; j < 12; ++j) EXPECT_NEAR(mean[j], 0.0, 1e-9) << j;
  const FeatureMatrix z_reference = centred.compute(speech);
  // Two frames reach into the zeros, so the means differ a little.
  EXPECT_LT(largest_difference(z.bottomRows(reference.rows() - 4), z_reference.bottomRows(reference.rows() - 4)), 0.2);
}

TEST(Mfcc, ResultDoesNotDependOnTheThreadCount) {
  const std::vector<float> x = noise(16000 * 12, 6);  // 1198 frames: several work blocks
  const MfccExtractor extractor(with_kind("MFCC_0_D_A"));
  EXPECT_EQ(extractor.compute(x, 1), extractor.compute(x, 2));
}

}  // namespace
}  // namespace lipmotion::audio
