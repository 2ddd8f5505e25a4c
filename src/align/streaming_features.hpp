// The aligner's features computed live, frame by frame, as audio arrives: the same MFCC statics
// as the offline extractor (bit for bit, MfccExtractor::FrameAnalyser), HTK's deltas and
// accelerations with the lookahead they need (DELTAWINDOW + ACCWINDOW frames, 40 ms by default),
// and, for a model trained with _Z, a causal cepstral mean in place of the utterance's mean,
// which a stream never has.
//
// The causal mean. Offline _Z subtracts the mean of the whole utterance from the static cepstra
// (c1 … cN and C0, not E). Live, frame t subtracts
//     m_t = (P p + sum_i λ^(n-i) s_i) / (P λ^n + sum_i λ^(n-i))       over the frames i < n so far,
// n being the frames computed when t is released (t plus the lookahead), λ = 1 - 1/window_frames.
// The prior p counts as P = prior_frames frames seen before the stream began, forgotten like any
// other frame. It is derived from the model rather than stored: a stream (a microphone, a GRID
// clip) starts in silence, and the model knows where silence sits relative to the utterance mean
// (its SIL states' means, in mean-normalised cepstra), so p = (mean of the first frames) - (the
// model's silence mean). Speech from the first frame makes p wrong; it fades over about P frames.
// The deltas and accelerations do not depend on the mean (the regression of a constant is zero),
// so they are computed from the raw statics and equal offline's up to rounding.
//
// Digital silence (a frame whose every sample is 0 at 16 bits: a muted microphone, zero padding)
// is handled as offline (audio/mfcc.hpp), causally: such a frame keeps HTK's floors (cepstra 0,
// log energy -1e10) and is flagged (released_digital_silence()); it never enters the causal mean
// (neither its sum nor its forgetting: the mean is what it would be with the zeros cut out), the
// prior is seeded from the first frames with sound whose windows the zeros do not reach
// (released_near_digital_silence()), and the regressions run within each run of
// frames of one kind, the run's edge frames replicated as at the stream's ends. Audio without
// digital silence takes the same arithmetic as before, bit for bit.
#pragma once

#include <cstdint>
#include <span>
#include <vector>

#include <Eigen/Core>

#include "align/acoustic_model.hpp"
#include "audio/mfcc.hpp"

namespace lipmotion::align {

struct CausalMeanOptions {
  double prior_frames = 100.0;    // weight of the prior, frames (0: the running mean of the frames alone)
  double window_frames = 1000.0;  // time constant of forgetting, frames (10 s at 10 ms)
  void validate() const;          // UsageError when out of range
};

class StreamingFeatures {
 public:
  // `silence_cepstra`: the mean-normalised static cepstra the model expects for silence (its
  // first cepstral_dimensions() values are used); ignored without _Z or with no prior. UsageError
  // for features a stream cannot make (ENORMALISE needs the utterance's maximum energy).
  StreamingFeatures(const audio::MfccOptions& options, const CausalMeanOptions& mean,
                    const Eigen::VectorXd& silence_cepstra);

  const audio::MfccOptions& options() const { return extractor_.options(); }
  int dimension() const { return options().dimension(); }
  // Frames after t that must have arrived before frame t is released.
  int lookahead_frames() const { return lookahead_; }
  // The statics that lose their mean under _Z: c1 … cN and C0.
  int cepstral_dimensions() const { return cepstral_; }

  // Samples at options().sample_rate, in 16-bit units (AudioClip's convention). Allocates only
  // when a chunk is larger than any before.
  void push(std::span<const float> samples);
  // No more samples: the last frames are released with HTK's edge replication, as offline.
  void end_of_input();
  // Writes the next frame's features (dimension() values) and returns true, or returns false
  // when the samples for it have not arrived yet (or, after end_of_input(), all were released).
  bool next(std::span<double> row);
  // Whether the frame next() released last is digital silence (its features then mean nothing).
  bool released_digital_silence() const { return released_silent_; }
  // Whether its window overlaps that of a frame of digital silence (itself included): a frame
  // cut by the zeros' edge, whose spectrum is the cut's as much as the sound's. Known at release
  // when the lookahead reaches as far as the windows overlap (the 4 frames of _D_A do: 2).
  bool released_near_digital_silence() const { return released_near_silence_; }

  std::int64_t frames_released() const { return released_; }
  std::uint64_t samples_pushed() const { return base_ + samples_.size(); }
  // The samples that the frames computed so far needed: the audio time, in samples, at which the
  // last frame next() released could be released.
  std::uint64_t samples_needed() const;

 private:
  bool compute_static();  // false when its samples have not arrived
  void compute_regressions(bool statics_complete);
  void regression(const RowMatrix& source, std::int64_t available, int window, std::int64_t t, RowMatrix& target) const;
  std::int64_t ready_frames() const;
  void seed_prior(std::int64_t first_sound);
  bool silent(std::int64_t t) const { return silent_[static_cast<std::size_t>(t % statics_.rows())] != 0; }
  double* ring_row(RowMatrix& ring, std::int64_t t) const { return ring.row(t % ring.rows()).data(); }
  const double* ring_row(const RowMatrix& ring, std::int64_t t) const { return ring.row(t % ring.rows()).data(); }

  audio::MfccExtractor extractor_;
  audio::MfccExtractor::FrameAnalyser analyser_;
  CausalMeanOptions mean_options_;
  Eigen::VectorXd silence_cepstra_;
  int statics_dimension_;
  int cepstral_;
  int delta_window_;  // 0 without _D
  int acc_window_;    // 0 without _A
  int lookahead_;
  bool causal_mean_;
  double forgetting_;  // λ

  std::vector<float> samples_;  // from absolute sample base_
  std::uint64_t base_ = 0;
  bool ended_ = false;
  RowMatrix statics_, deltas_, accelerations_;  // rings of the recent frames
  std::vector<char> silent_;                    // ring, as statics_: the frame is digital silence
  bool released_silent_ = false;
  bool released_near_silence_ = false;
  int overlapping_frames_;  // frames either side whose windows overlap a frame's
  bool seeded_ = false;     // the prior is in the mean
  std::int64_t statics_count_ = 0, deltas_count_ = 0, accelerations_count_ = 0, released_ = 0;
  Eigen::VectorXd weighted_sum_;  // cepstral dims: decayed sum of the statics (and the prior)
  double weight_ = 0.0;           // its decayed count
  Eigen::VectorXd mean_;
};

}  // namespace lipmotion::align
