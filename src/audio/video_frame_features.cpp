#include "audio/video_frame_features.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>

#include <fmt/format.h>

#include "audio/mfcc.hpp"
#include "audio/mfcc_options.hpp"
#include "core/error.hpp"

namespace lipmotion::audio {
namespace {

MfccOptions analysis_options() {
  MfccOptions options;
  options.sample_rate = kVideoFrameFeatureSampleRate;
  options.set("TARGETKIND", "MFCC_E");
  options.validate();
  return options;
}

// The first 10 ms frame whose window starts at or after video frame t's start: ceil(t·den·rate /
// (num·shift)), in integers so that no frame is dealt twice or lost over a long clip.
std::int64_t first_audio_frame(std::int64_t t, const FrameRate& fps, std::int64_t rate, std::int64_t shift) {
  const std::int64_t numerator = t * fps.den * rate;
  const std::int64_t denominator = fps.num * shift;
  return (numerator + denominator - 1) / denominator;
}

// Digital silence's LZERO energy replaced by the quietest sounding frame's.
void floor_silent_energy(FeatureMatrix& mfcc, Eigen::Index energy) {
  constexpr double kLzeroBelow = -1e9;
  double quietest = std::numeric_limits<double>::infinity();
  for (Eigen::Index j = 0; j < mfcc.rows(); ++j)
    if (mfcc(j, energy) > kLzeroBelow) quietest = std::min(quietest, mfcc(j, energy));
  if (!std::isfinite(quietest)) quietest = 0.0;
  for (Eigen::Index j = 0; j < mfcc.rows(); ++j) mfcc(j, energy) = std::max(mfcc(j, energy), quietest);
}

}  // namespace

FeatureMatrix video_frame_features(const media::AudioClip& clip, const FrameRate& fps, std::size_t frames) {
  if (frames == 0) throw Error("no video frames to give audio features to");
  if (clip.sample_rate != kVideoFrameFeatureSampleRate)
    throw Error(fmt::format("the audio is at {} Hz, its video-frame features are defined at {} Hz", clip.sample_rate,
                            kVideoFrameFeatureSampleRate));
  if (fps.num <= 0 || fps.den <= 0) throw Error("the frame rate must be positive: " + fps.to_string());
  const MfccOptions options = analysis_options();
  FeatureMatrix mfcc = compute_mfcc(clip, options, 1);
  if (mfcc.rows() == 0) throw Error(fmt::format("{:.3f} s of audio is shorter than one 25 ms window", clip.duration()));
  const Eigen::Index statics = mfcc.cols();
  floor_silent_energy(mfcc, statics - 1);

  const auto shift = static_cast<std::int64_t>(options.target_rate / 1e7 * kVideoFrameFeatureSampleRate + 0.5);
  const auto rows = static_cast<Eigen::Index>(frames);
  FeatureMatrix averaged(rows, statics);
  for (Eigen::Index t = 0; t < rows; ++t) {
    const std::int64_t begin = first_audio_frame(t, fps, kVideoFrameFeatureSampleRate, shift);
    std::int64_t end = first_audio_frame(t + 1, fps, kVideoFrameFeatureSampleRate, shift);
    // A video frame shorter than 10 ms may hold no window start: it takes the frame before.
    const std::int64_t first = begin < end ? begin : std::max<std::int64_t>(begin - 1, 0);
    end = std::max(end, first + 1);
    averaged.row(t).setZero();
    for (std::int64_t j = first; j < end; ++j)
      averaged.row(t) += mfcc.row(static_cast<Eigen::Index>(std::min<std::int64_t>(j, mfcc.rows() - 1)));
    averaged.row(t) /= static_cast<double>(end - first);
  }
  averaged.rowwise() -= averaged.colwise().mean();
  FeatureMatrix features(rows, 2 * statics);
  features.leftCols(statics) = averaged;
  features.rightCols(statics) = regression_deltas(averaged, 2);
  return features;
}

FeatureMatrix video_frame_features(const std::filesystem::path& recording, const FrameRate& fps, std::size_t frames) {
  return video_frame_features(media::decode_audio(recording, kVideoFrameFeatureSampleRate), fps, frames);
}

}  // namespace lipmotion::audio
