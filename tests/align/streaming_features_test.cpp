// The live features against the offline ones: streaming MFCC statics bit for bit equal to the
// offline extractor's, deltas and accelerations equal up to rounding, the causal mean as
// documented, digital silence kept out.
#include <algorithm>
#include <cmath>

#include <gtest/gtest.h>

#include "align/features.hpp"
#include "align/streaming_features.hpp"
#include "audio/mfcc.hpp"
#include "core/error.hpp"
#include "sample_clip.hpp"

namespace lipmotion::align {
namespace {

using testing::clip_samples;

// Streams `samples` in chunks of `chunk` and returns every frame released (and, into `silent`
// when given, whether each is digital silence).
RowMatrix stream_features(const std::vector<float>& samples, const audio::MfccOptions& options,
                          const CausalMeanOptions& mean, std::size_t chunk,
                          const Eigen::VectorXd& silence = Eigen::VectorXd::Zero(13),
                          std::vector<bool>* silent = nullptr) {
  StreamingFeatures features(options, mean, silence);
  std::vector<std::vector<double>> rows;
  std::vector<double> row(static_cast<std::size_t>(features.dimension()));
  const auto drain = [&] {
    while (features.next(row)) {
      rows.push_back(row);
      if (silent != nullptr) silent->push_back(features.released_digital_silence());
    }
  };
  for (std::size_t first = 0; first < samples.size(); first += chunk) {
    features.push({samples.data() + first, std::min(chunk, samples.size() - first)});
    drain();
    // No frame is held back longer than its lookahead needs.
    if (features.samples_pushed() >=
        features.samples_needed() + 10 * static_cast<std::uint64_t>(options.shift_samples()))
      ADD_FAILURE() << "frames held back";
  }
  features.end_of_input();
  drain();
  RowMatrix out(static_cast<Eigen::Index>(rows.size()), features.dimension());
  for (std::size_t t = 0; t < rows.size(); ++t)
    out.row(static_cast<Eigen::Index>(t)) = Eigen::Map<const Eigen::RowVectorXd>(rows[t].data(), features.dimension());
  return out;
}

TEST(StreamingFeatures, StaticsAreBitIdenticalToOfflineAndRegressionsEqual) {
  audio::MfccOptions options = default_feature_options(false);
  options.target_kind = audio::ParameterKind::parse("MFCC_E_D_A");  // the shipped model's kind, without _Z
  const RowMatrix offline = audio::compute_mfcc(clip_samples(), options);
  for (const std::size_t chunk : {1ul, 37ul, 160ul, 4096ul, 1000000ul}) {
    const RowMatrix live = stream_features(clip_samples(), options, {}, chunk);
    ASSERT_EQ(live.rows(), offline.rows()) << chunk;
    ASSERT_EQ(live.cols(), 39);
    for (Eigen::Index t = 0; t < live.rows(); ++t)
      for (Eigen::Index c = 0; c < 13; ++c) ASSERT_EQ(live(t, c), offline(t, c)) << "frame " << t << " column " << c;
    EXPECT_LT((live - offline).cwiseAbs().maxCoeff(), 1e-9) << chunk;
  }
}

TEST(StreamingFeatures, DitheredStaticsAreBitIdenticalToo) {
  audio::MfccOptions options = default_feature_options(false);
  options.target_kind = audio::ParameterKind::parse("MFCC_0_D");
  options.add_dither = 1.0;
  const RowMatrix offline = audio::compute_mfcc(clip_samples(), options);
  const RowMatrix live = stream_features(clip_samples(), options, {}, 333);
  ASSERT_EQ(live.rows(), offline.rows());
  EXPECT_EQ((live.leftCols(13) - offline.leftCols(13)).cwiseAbs().maxCoeff(), 0.0);
  EXPECT_LT((live - offline).cwiseAbs().maxCoeff(), 1e-9);
}

TEST(StreamingFeatures, CausalMeanIsTheRunningMeanWithItsPrior) {
  audio::MfccOptions options = default_feature_options(true);
  options.target_kind = audio::ParameterKind::parse("MFCC_E_D_A_Z");
  audio::MfccOptions raw_options = options;
  raw_options.target_kind = audio::ParameterKind::parse("MFCC_E_D_A");
  const RowMatrix offline = audio::compute_mfcc(clip_samples(), options);  // the utterance's mean removed
  const RowMatrix raw = audio::compute_mfcc(clip_samples(), raw_options);
  const Eigen::Index T = raw.rows();

  // The mean frame t loses: the frames computed when it is released (t and its lookahead of 4),
  // weighted by λ^age, and the prior counted as P frames at frame 4, forgotten alike.
  const auto expected_mean = [&](Eigen::Index t, double P, double lambda, const Eigen::RowVectorXd& prior) {
    const Eigen::Index n = std::min(t + 5, T);
    Eigen::RowVectorXd sum = Eigen::RowVectorXd::Zero(12);
    double weight = 0.0;
    for (Eigen::Index i = 0; i < n; ++i) {
      sum += std::pow(lambda, static_cast<double>(n - 1 - i)) * raw.row(i).head(12);
      weight += std::pow(lambda, static_cast<double>(n - 1 - i));
    }
    const double prior_weight = P * std::pow(lambda, static_cast<double>(n - 5));
    return Eigen::RowVectorXd((sum + prior_weight * prior) / (weight + prior_weight));
  };

  // Without a prior and with (nearly) no forgetting, the last frames lose the utterance's mean,
  // as offline.
  const double long_window = 1e9;
  const RowMatrix running = stream_features(clip_samples(), options, {0.0, long_window}, 160);
  ASSERT_EQ(running.rows(), T);
  EXPECT_LT((running.rightCols(26) - offline.rightCols(26)).cwiseAbs().maxCoeff(), 1e-9);  // deltas ignore the mean
  EXPECT_LT((running.row(T - 1) - offline.row(T - 1)).cwiseAbs().maxCoeff(), 1e-5);
  for (const Eigen::Index t : {Eigen::Index{0}, Eigen::Index{50}, T - 10}) {
    const Eigen::RowVectorXd mean = expected_mean(t, 0.0, 1.0 - 1.0 / long_window, Eigen::RowVectorXd::Zero(12));
    EXPECT_LT((running.row(t).head(12) - (raw.row(t).head(12) - mean)).cwiseAbs().maxCoeff(), 1e-9) << t;
    EXPECT_EQ(running(t, 12), raw(t, 12)) << "E keeps its own value";
  }

  // With a prior: the opening frames' mean minus the model's silence mean.
  const Eigen::VectorXd silence = Eigen::VectorXd::LinSpaced(13, -1.0, 1.0);
  const double P = 50.0, window = 200.0;
  const RowMatrix primed = stream_features(clip_samples(), options, {P, window}, 160, silence);
  const Eigen::RowVectorXd prior = raw.topRows(5).leftCols(12).colwise().mean() - silence.head(12).transpose();
  for (const Eigen::Index t : {Eigen::Index{0}, Eigen::Index{100}, T - 10}) {
    const Eigen::RowVectorXd mean = expected_mean(t, P, 1.0 - 1.0 / window, prior);
    EXPECT_LT((primed.row(t).head(12) - (raw.row(t).head(12) - mean)).cwiseAbs().maxCoeff(), 1e-9) << t;
  }
}

// 1 s of zeros, the clip, 0.5 s of zeros, the clip's first second: digital silence before any
// sound and between sounds.
std::vector<float> clip_with_zeros() {
  std::vector<float> samples(16000, 0.0f);
  samples.insert(samples.end(), clip_samples().begin(), clip_samples().end());
  samples.insert(samples.end(), 8000, 0.0f);
  samples.insert(samples.end(), clip_samples().begin(), clip_samples().begin() + 16000);
  return samples;
}

TEST(StreamingFeatures, DigitalSilenceStaysOutOfTheMeanAndTheRegressions) {
  audio::MfccOptions options = default_feature_options(true);
  options.target_kind = audio::ParameterKind::parse("MFCC_E_D_A_Z");
  audio::MfccOptions raw_options = options;
  raw_options.target_kind = audio::ParameterKind::parse("MFCC_E_D_A");
  const std::vector<float> samples = clip_with_zeros();
  // Offline: the statics, and the regressions within the runs of digital silence and sound.
  const RowMatrix raw = audio::compute_mfcc(samples, raw_options);
  const std::vector<bool> offline_silent = audio::MfccExtractor(raw_options).digital_silence(samples);
  const Eigen::Index T = raw.rows();
  const std::size_t inner_zeros = (16000 + clip_samples().size() + 4000) / 160;
  ASSERT_TRUE(offline_silent[50] && !offline_silent[150] && offline_silent[inner_zeros] && !offline_silent[T - 10]);

  const double long_window = 1e9;
  std::vector<bool> silent;
  const RowMatrix live = stream_features(samples, options, {0.0, long_window}, 160, Eigen::VectorXd::Zero(13), &silent);
  ASSERT_EQ(live.rows(), T);
  EXPECT_EQ(silent, offline_silent);
  // The deltas and accelerations are offline's, within runs: no -1e10 reaches the sound frames.
  EXPECT_LT((live.rightCols(26) - raw.rightCols(26)).cwiseAbs().maxCoeff(), 1e-6);
  EXPECT_EQ(live.col(12), raw.col(12)) << "E keeps its own value, LZERO in digital silence";
  for (Eigen::Index t = 0; t < T; ++t)
    if (!silent[static_cast<std::size_t>(t)]) {
      ASSERT_LT(live.row(t).cwiseAbs().maxCoeff(), 1e3) << t;
    }

  // The causal mean of frame t: the mean of the frames with sound among those computed when it is
  // released (t and its lookahead of 4), the zeros neither counted nor forgetting anything.
  const double lambda = 1.0 - 1.0 / long_window;
  const auto sound_mean = [&](Eigen::Index t) {
    Eigen::RowVectorXd sum = Eigen::RowVectorXd::Zero(12);
    double weight = 0.0, age = 0.0;  // age: frames with sound after frame i
    for (Eigen::Index i = std::min(t + 5, T) - 1; i >= 0; --i) {
      if (silent[static_cast<std::size_t>(i)]) continue;
      sum += std::pow(lambda, age) * raw.row(i).head(12);
      weight += std::pow(lambda, age);
      age += 1.0;
    }
    return Eigen::RowVectorXd(sum / weight);
  };
  const auto first_sound = static_cast<Eigen::Index>(std::find(silent.begin(), silent.end(), false) - silent.begin());
  for (const Eigen::Index t : {first_sound, first_sound + 100, T - 10})
    EXPECT_LT((live.row(t).head(12) - (raw.row(t).head(12) - sound_mean(t))).cwiseAbs().maxCoeff(), 1e-9) << t;

  // The prior is seeded from the first frames with sound whose windows the zeros do not reach
  // (two frames after the last frame of zeros, whose windows overlap it), not from the zeros.
  const Eigen::Index first_clean = first_sound + 2;
  const Eigen::VectorXd model_silence = Eigen::VectorXd::LinSpaced(13, -1.0, 1.0);
  const double P = 50.0;
  std::vector<bool> near;
  StreamingFeatures streamed(options, {P, long_window}, model_silence);
  std::vector<double> row(static_cast<std::size_t>(streamed.dimension()));
  RowMatrix primed(T, streamed.dimension());
  streamed.push(samples);
  streamed.end_of_input();
  for (Eigen::Index t = 0; streamed.next(row); ++t) {
    primed.row(t) = Eigen::Map<const Eigen::RowVectorXd>(row.data(), streamed.dimension());
    near.push_back(streamed.released_near_digital_silence());
  }
  ASSERT_EQ(near.size(), silent.size());
  // All samples pushed before the end and read after it: the same deltas as read on the way.
  EXPECT_LT((primed.rightCols(26) - raw.rightCols(26)).cwiseAbs().maxCoeff(), 1e-6);
  const auto zeros_start =
      static_cast<std::size_t>(std::find(silent.begin() + first_sound, silent.end(), true) - silent.begin());
  EXPECT_TRUE(near[static_cast<std::size_t>(first_sound)] && near[static_cast<std::size_t>(first_sound + 1)]);
  EXPECT_FALSE(near[static_cast<std::size_t>(first_clean)]);
  EXPECT_TRUE(near[zeros_start - 1] && near[zeros_start - 2] && !near[zeros_start - 3]) << "cut by the zeros after it";
  const Eigen::RowVectorXd prior =
      raw.middleRows(first_clean, 5).leftCols(12).colwise().mean() - model_silence.head(12).transpose();
  const double sound_before = static_cast<double>(first_clean + 5 - first_sound);  // the frames with sound so far
  const Eigen::RowVectorXd expected = (P * prior + sound_mean(first_clean) * sound_before) / (P + sound_before);
  EXPECT_LT((primed.row(first_clean).head(12) - (raw.row(first_clean).head(12) - expected)).cwiseAbs().maxCoeff(),
            1e-6);

  // Audio without digital silence is computed as before: the clip's own frames, after the
  // zeros, are those of the clip alone, once the edge of the zeros is out of reach.
  audio::MfccOptions plain = raw_options;
  const RowMatrix alone = stream_features(clip_samples(), plain, {}, 160);
  const RowMatrix after_zeros = stream_features(samples, plain, {}, 160);
  for (Eigen::Index t = 10; t < alone.rows() - 10; ++t) ASSERT_EQ(after_zeros.row(100 + t), alone.row(t)) << t;
}

TEST(StreamingFeatures, ShortAndEmptyInputReleaseWhatOfflineWould) {
  const audio::MfccOptions options = default_feature_options(true);
  for (const std::size_t samples : {0ul, 399ul, 400ul, 401ul, 560ul, 1200ul}) {
    const std::vector<float> head(clip_samples().begin(),
                                  clip_samples().begin() + static_cast<std::ptrdiff_t>(samples));
    const RowMatrix live = stream_features(head, options, {}, 100);
    EXPECT_EQ(live.rows(), audio::MfccExtractor(options).frame_count(samples)) << samples;
  }
}

TEST(StreamingFeatures, RefusesFeaturesThatNeedTheWholeUtterance) {
  audio::MfccOptions options = default_feature_options(true);
  options.normalise_energy = true;
  options.target_kind = audio::ParameterKind::parse("MFCC_E_D_A_Z");
  EXPECT_THROW(StreamingFeatures(options, {}, Eigen::VectorXd::Zero(13)), UsageError);
  EXPECT_THROW((CausalMeanOptions{-1.0, 100.0}.validate()), UsageError);
  EXPECT_THROW((CausalMeanOptions{10.0, 0.5}.validate()), UsageError);
}
}  // namespace
}  // namespace lipmotion::align
