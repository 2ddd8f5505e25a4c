// The motion filter: what the speech-synthesis field learnt about over-smoothing, for every model.
// A most likely path moves too little (every model averages over the ways a phone is said, the
// way HMM speech synthesis flattens its spectra: Toda and Tokuda 2007's global variance,
// Takamichi et al. 2014's modulation spectrum). The filter restores the real face's motion with
// the least error, learnt once per model from its own training data:
//
//   ŷ_t = m + Σ_{j=-P..F} h_j (x_{t+j} − m)       per feature, x the model's most likely path,
//                                                 m the training mean, edges replicated
//
// and the taps h minimise the squared error to the real tracks under the constraint that the
// output moves like them, accelerates no more than they do and strays from the mean at least as
// far (optionally: the global variance, Toda and Tokuda 2007's constraint on statics):
//
//   min_h  Σ_t (y_t − ŷ_t)²   subject to   Σ_t (Δŷ_t)² = ρ_v² Σ_t (Δy_t)²,
//                                          Σ_t (Δ²ŷ_t)² ≤ ρ_a² Σ_t (Δ²y_t)²,
//                                          Σ_t (ŷ_t − m)² ≥ ρ_g² Σ_t (u_t − m)²
//
// (Δ the first, Δ² the second difference within each sequence; ρ_v, ρ_a, ρ_g the targets, ρ_g = 0
// for no variance bound), over the training tracks' own most likely paths. The least-error path
// under-reaches the extremes (the mouth opens too little at open vowels, closes too little in
// silence); the variance bound holds its spread to that of u, the real tracks themselves (Toda
// and Tokuda's global variance) or, as the models fit it, each frame's phone's mean face in the
// real tracks: the part of the real spread the phones explain, so that a feature the phones
// hardly predict is not amplified into error. A velocity constraint alone makes the
// filter boost the highest modulation frequencies, which overshoots in acceleration; the bound stops that. It is a
// bound, not an equality: pushing the acceleration up to a target the velocity does not bring takes taps of alternating
// sign and large gain that fit the training paths and amplify every other path's detail. With R = Σ w_t w_t', c = Σ w_t
// (y_t − m), Q_v = Σ Δw_t Δw_t', Q_a = Σ Δ²w_t Δ²w_t' (w_t the window of x − m) and the Lagrangian L(h, μ) = |y − Wh|²
// − Σ_i μ_i (h'Q_i h − t_i) (μ_a ≤ 0 for the bound), the stationary taps are h(μ) = (R − μ_v Q_v − μ_a Q_a)^{-1} c.
// Where M(μ) = R − μ_v Q_v − μ_a Q_a is positive definite, L(·, μ) is convex, so h(μ) is its global minimum; if h(μ)
// meets the velocity constraint and the bound (with μ_a = 0 or the bound met exactly), every feasible h' has |y − Wh'|²
// ≥ L(h', μ) ≥ L(h(μ), μ) = |y − Wh(μ)|²: h(μ) is the constrained optimum. The multipliers maximise the concave dual
// D(μ) = min_h L(h, μ), whose gradient is the constraint shortfall (t_i − h'Q_i h), nonincreasing in each μ_i: for each
// μ_a the velocity's μ_v is a root of its shortfall, and μ_a ≤ 0 the root of the acceleration's, both by bisection
// (robust where Newton's method runs into the domain's edge). The variance bound's multiplier μ_g ≥ 0 adds −μ_g R to M,
// which makes the taps a gain s = 1/(1 − μ_g) times the taps of the motion constraints alone at the targets t/s²: s is
// a third bisection, on the variance's shortfall (motion_filter.cpp). M stays ≥ 10^{-3} R (a gain cap: where the
// targets need more, the filter stops short of them, never past). Its frequency response is a learnt
// modulation-spectrum gain; with F > 0 its taps can also shift each transition in time. The filter is a linear FIR per
// feature, so it streams with a latency of F frames. Outputs stay within the training tracks' range widened by a tenth
// on either side.
//
// Live (FilterTiming::live), the filter does not wait for its future taps: frame t is the offline
// filter's frame t of the path as it stands at t, the inputs after t replaced by frame t itself
// (the filter's own rule at a sequence's end: the edge replicated). A live page that shows each
// frame as soon as its phone is known cannot wait the F frames the offline filter needs; the live
// form has no latency of its own, and costs some of the filter's motion (the future taps see no
// change coming) and its timing of transitions.
#pragma once

#include <algorithm>
#include <cstdint>
#include <filesystem>
#include <memory>
#include <span>

#include <Eigen/Core>
#include <nlohmann/json.hpp>

#include "dynamics/model.hpp"
#include "dynamics/parameters.hpp"
#include "track/track.hpp"

namespace lipmotion::dynamics {

// Whether the filter waits for its future inputs (offline) or takes the newest frame for them (live).
enum class FilterTiming { offline, live };

class MotionFilter {
 public:
  // Fits the taps from pairs of (most likely path, real track) of the same shape. `spread`
  // (optional, one per pair, of the same shape) holds the tracks whose deviation from the mean
  // the variance bound refers to; the real tracks when empty.
  static MotionFilter fit(std::span<const FeatureMatrix> paths, std::span<const FeatureMatrix> real,
                          const MotionFilterOptions& options, std::span<const FeatureMatrix> spread = {});

  Eigen::Index dim() const { return taps_.rows(); }
  int past() const { return past_; }
  int future() const { return future_; }
  // dim x (past + future + 1): column j is the tap on x_{t + j − past}.
  const Eigen::MatrixXd& taps() const { return taps_; }
  const Eigen::RowVectorXd& mean() const { return mean_; }

  // The filtered path (frames x dim) of a most likely path; live, row t from rows 0..t only, as
  // the live stream gives it.
  FeatureMatrix apply(const FeatureMatrix& path, FilterTiming timing = FilterTiming::offline) const;
  // A stream that filters `inner`'s frames: `future()` frames behind it, or live as they come (no
  // latency added). The filter must outlive the stream.
  std::unique_ptr<FrameStream> wrap(std::unique_ptr<FrameStream> inner,
                                    FilterTiming timing = FilterTiming::offline) const;

  // One output frame from a window of past + future + 1 input rows (row pointers, oldest first),
  // clamped to the output's bounds. Where a row is missing (a sequence's edge, or a future not
  // known yet), the window holds the nearest one.
  void filter_frame(const double* const* window, double* out) const;

  // Output frame t of a sequence whose frames first..last are known (row(i) points at frame i):
  // each tap's input outside them is the nearest known frame. `window` is scratch of past +
  // future + 1 pointers.
  template <class Row>
  void filter_at(std::int64_t t, std::int64_t first, std::int64_t last, Row&& row, const double** window,
                 double* out) const {
    for (int j = -past_; j <= future_; ++j) window[j + past_] = row(std::clamp<std::int64_t>(t + j, first, last));
    filter_frame(window, out);
  }

  nlohmann::json to_json() const;
  static MotionFilter from_json(const nlohmann::json& json, Eigen::Index dim, const std::filesystem::path& source);

 private:
  int past_ = 0, future_ = 0;
  Eigen::MatrixXd taps_;
  Eigen::RowVectorXd mean_;  // training mean
  OutputBounds bounds_;
};

}  // namespace lipmotion::dynamics
