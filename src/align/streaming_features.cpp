#include "align/streaming_features.hpp"

#include <algorithm>
#include <cmath>

#include "core/error.hpp"

namespace lipmotion::align {

void CausalMeanOptions::validate() const {
  if (!(prior_frames >= 0.0 && prior_frames <= 1e6))
    throw UsageError("the cepstral mean's prior weight must be 0 to 1e6 frames");
  if (!(window_frames >= 10.0 && window_frames <= 1e9))
    throw UsageError("the cepstral mean's window must be 10 to 1e9 frames");
}

namespace {

const audio::MfccOptions& streamable(const audio::MfccOptions& options) {
  options.validate();
  if (options.target_kind.has(audio::kEnergy) && options.normalise_energy)
    throw UsageError("ENORMALISE needs the whole utterance's maximum energy: these features cannot be computed live");
  return options;
}

}  // namespace

StreamingFeatures::StreamingFeatures(const audio::MfccOptions& options, const CausalMeanOptions& mean,
                                     const Eigen::VectorXd& silence_cepstra)
    : extractor_(streamable(options)),
      analyser_(extractor_),
      mean_options_(mean),
      statics_dimension_(options.static_dimension()),
      cepstral_(options.num_ceps + (options.target_kind.has(audio::kZerothCepstrum) ? 1 : 0)),
      delta_window_(options.target_kind.has(audio::kDelta) ? options.delta_window : 0),
      acc_window_(options.target_kind.has(audio::kAcceleration) ? options.acc_window : 0),
      lookahead_(delta_window_ + acc_window_),
      causal_mean_(options.target_kind.has(audio::kZeroMean)),
      forgetting_(1.0 - 1.0 / mean.window_frames),
      overlapping_frames_((extractor_.window_samples() - 1) / extractor_.shift_samples()) {
  mean.validate();
  if (causal_mean_ && mean.prior_frames > 0 && silence_cepstra.size() < cepstral_)
    throw Error("internal error: the model's silence mean has fewer dimensions than the cepstra");
  silence_cepstra_ = causal_mean_ ? silence_cepstra.head(std::min<Eigen::Index>(silence_cepstra.size(), cepstral_))
                                  : Eigen::VectorXd();
  // A delta needs the statics DELTAWINDOW either side, an acceleration the deltas ACCWINDOW either
  // side: the rings hold every frame still needed, with room to spare.
  const Eigen::Index ring = 2 * (lookahead_ + 1) + 2;
  statics_.resize(ring, statics_dimension_);
  deltas_.resize(ring, statics_dimension_);
  accelerations_.resize(ring, statics_dimension_);
  silent_.assign(static_cast<std::size_t>(ring), 0);
  weighted_sum_ = Eigen::VectorXd::Zero(cepstral_);
  mean_ = Eigen::VectorXd::Zero(cepstral_);
  samples_.reserve(static_cast<std::size_t>(extractor_.window_samples() + 4 * extractor_.shift_samples()));
}

void StreamingFeatures::push(std::span<const float> samples) {
  if (ended_) throw Error("internal error: samples pushed after the end of the input");
  // Drop the samples no future frame reads (the next frame starts at statics_count_ * shift).
  const std::uint64_t next_start =
      static_cast<std::uint64_t>(statics_count_) * static_cast<std::uint64_t>(extractor_.shift_samples());
  const std::uint64_t unused = std::min<std::uint64_t>(next_start - std::min(next_start, base_), samples_.size());
  samples_.erase(samples_.begin(), samples_.begin() + static_cast<std::ptrdiff_t>(unused));
  base_ += unused;
  samples_.insert(samples_.end(), samples.begin(), samples.end());
}

void StreamingFeatures::end_of_input() { ended_ = true; }

std::uint64_t StreamingFeatures::samples_needed() const {
  if (ended_) return samples_pushed();
  if (statics_count_ == 0) return 0;
  return static_cast<std::uint64_t>(statics_count_ - 1) * static_cast<std::uint64_t>(extractor_.shift_samples()) +
         static_cast<std::uint64_t>(extractor_.window_samples());
}

bool StreamingFeatures::compute_static() {
  const std::uint64_t start =
      static_cast<std::uint64_t>(statics_count_) * static_cast<std::uint64_t>(extractor_.shift_samples());
  if (start < base_ || start + static_cast<std::uint64_t>(extractor_.window_samples()) > samples_pushed()) return false;
  double* row = ring_row(statics_, statics_count_);
  const float* frame = samples_.data() + (start - base_);
  analyser_.statics(frame, start, row);
  const bool frame_silent = extractor_.is_digital_silence(frame);
  silent_[static_cast<std::size_t>(statics_count_ % statics_.rows())] = frame_silent;
  ++statics_count_;
  if (causal_mean_ && !frame_silent) {
    const Eigen::Map<const Eigen::VectorXd> cepstra(row, cepstral_);
    weighted_sum_ = forgetting_ * weighted_sum_ + cepstra;
    weight_ = forgetting_ * weight_ + 1.0;
  }
  return true;
}

// HTK's regression at frame t over the `available` frames of `source` so far, within t's run of
// frames of one kind (digital silence or sound), the run's first frame replicated before it and
// its last after it (the stream's first frame, and once the input has ended its last, are run
// edges): regression_deltas()'s arithmetic, one frame at a time.
void StreamingFeatures::regression(const RowMatrix& source, std::int64_t available, int window, std::int64_t t,
                                   RowMatrix& target) const {
  double denominator = 0.0;
  for (int k = 1; k <= window; ++k) denominator += 2.0 * k * k;
  double* out = ring_row(target, t);
  std::fill(out, out + statics_dimension_, 0.0);
  const bool kind = silent(t);
  std::int64_t last = t, first = t;  // the run's frames reached so far either side
  for (int k = 1; k <= window; ++k) {
    if (last == t + k - 1 && t + k < available && silent(t + k) == kind) last = t + k;
    if (first == t - k + 1 && t - k >= 0 && silent(t - k) == kind) first = t - k;
    const double* ahead = ring_row(source, last);
    const double* behind = ring_row(source, first);
    for (int c = 0; c < statics_dimension_; ++c) out[c] += k * (ahead[c] - behind[c]);
  }
  for (int c = 0; c < statics_dimension_; ++c) out[c] /= denominator;
}

void StreamingFeatures::compute_regressions(bool statics_complete) {
  if (delta_window_ == 0) return;
  while (deltas_count_ < statics_count_ && (statics_complete || deltas_count_ + delta_window_ < statics_count_)) {
    regression(statics_, statics_count_, delta_window_, deltas_count_, deltas_);
    ++deltas_count_;
  }
  if (acc_window_ == 0) return;
  const bool deltas_complete = statics_complete && deltas_count_ == statics_count_;
  while (accelerations_count_ < deltas_count_ &&
         (deltas_complete || accelerations_count_ + acc_window_ < deltas_count_)) {
    regression(deltas_, deltas_count_, acc_window_, accelerations_count_, accelerations_);
    ++accelerations_count_;
  }
}

std::int64_t StreamingFeatures::ready_frames() const {
  return acc_window_ > 0 ? accelerations_count_ : delta_window_ > 0 ? deltas_count_ : statics_count_;
}

void StreamingFeatures::seed_prior(std::int64_t first_sound) {
  // The frames with sound computed so far (the first frame with sound and its lookahead) stand
  // for the stream's opening silence.
  Eigen::VectorXd opening = Eigen::VectorXd::Zero(cepstral_);
  int sound = 0;
  for (std::int64_t t = first_sound; t < statics_count_; ++t) {
    if (silent(t)) continue;
    opening += Eigen::Map<const Eigen::VectorXd>(ring_row(statics_, t), cepstral_);
    ++sound;
  }
  opening /= static_cast<double>(sound);
  weighted_sum_ += mean_options_.prior_frames * (opening - silence_cepstra_);
  weight_ += mean_options_.prior_frames;
}

bool StreamingFeatures::next(std::span<double> row) {
  if (row.size() != static_cast<std::size_t>(dimension())) throw Error("internal error: feature row of the wrong size");
  while (released_ >= ready_frames()) {
    const bool computed = compute_static();
    // The last frames replicate the last one only once no more can come (not merely once the
    // input has ended: samples pushed before the end may hold more frames).
    compute_regressions(ended_ && !computed);
    if (!computed && released_ >= ready_frames()) return false;
  }
  const std::int64_t t = released_++;
  const double* statics = ring_row(statics_, t);
  std::copy(statics, statics + statics_dimension_, row.data());
  released_silent_ = silent(t);
  released_near_silence_ = released_silent_;
  for (std::int64_t k = std::max<std::int64_t>(0, t - overlapping_frames_);
       k < std::min<std::int64_t>(statics_count_, t + overlapping_frames_ + 1) && !released_near_silence_; ++k)
    released_near_silence_ = silent(k);
  // Digital silence keeps its floors: there is no mean to subtract before the first sound. The
  // prior comes from the first frames with sound that the zeros' edge does not cut (a frame of
  // sound between zeros is not the room's silence).
  if (causal_mean_ && !released_silent_) {
    if (!seeded_ && !released_near_silence_ && mean_options_.prior_frames > 0) {
      seed_prior(t);
      seeded_ = true;
    }
    mean_ = weighted_sum_ / weight_;
    for (int c = 0; c < cepstral_; ++c) row[static_cast<std::size_t>(c)] -= mean_[c];
  }
  if (delta_window_ > 0) {
    const double* deltas = ring_row(deltas_, t);
    std::copy(deltas, deltas + statics_dimension_, row.data() + statics_dimension_);
  }
  if (acc_window_ > 0) {
    const double* accelerations = ring_row(accelerations_, t);
    std::copy(accelerations, accelerations + statics_dimension_, row.data() + 2 * statics_dimension_);
  }
  return true;
}

}  // namespace lipmotion::align
