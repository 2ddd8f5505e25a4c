// The residual process: the real face's motion that no most likely path has. A most likely path
// (filtered or not) is a deterministic, smooth function of the phones: where a phone lasts, it
// stands still, while the real face (and its tracker) never does. A classifier tells the two
// apart by that alone (docs/EVALUATION.md, "Real or generated"): a window of a generated track is
// either frozen or moving fast, a real one always moves a little. The speech-synthesis remedy is
// to restore the variance a most likely path lacks (Toda and Tokuda 2007's global variance,
// Takamichi et al. 2014's modulation spectrum); here it is restored as a stationary random
// process with the spectrum of the real tracks' residuals, added to the model's path:
//
//   ŷ_t = x_t + n_t,   n_t,k = Σ_{j=1..p} a_kj n_{t−j,k} + σ_k ε_t,k,   ε ~ N(0, 1) i.i.d.
//
// per feature k, x the model's path (motion-filtered when the model has a filter). The AR(p)
// coefficients a_k and innovations σ_k come from the Yule–Walker equations of the residuals
// r = y − x of the training tracks (autocovariances pooled over the sequences, each around its own
// mean: a clip's mean residual is an offset, not motion; solved by Levinson–Durbin, so the process
// is stationary): the residuals' modulation spectrum, per feature.
// One gain g scales every σ_k so that the output's velocity variance, summed over the features,
// meets the target:
//
//   g² Σ_k E(Δr_k)² = max(0, ρ_v² Σ_k Σ_t (Δy_tk)² − Σ_k Σ_t (Δx_tk)²) / Σ_t 1   (Δ within sequences)
//
// The path and the process are independent, so E(Δŷ)² = E(Δx)² + E(Δn)²: on the training tracks
// the output moves at ρ_v of the real velocity in expectation. One gain for all features keeps
// the residuals' relative sizes: every feature gets the floor of motion its real residual has
// (a per-feature fill would leave the features whose path already moves enough frozen). The process
// keeps the path's timing (it only adds), and its first p values are drawn from its stationary
// distribution, so its variance does not depend on the frame. Draws are deterministic for a seed
// (a 64-bit Mersenne Twister and Box–Muller, the same with every compiler); the process is causal,
// so a stream gives the same frames as the whole sequence. Outputs stay within the training
// tracks' range widened by a tenth on either side.
#pragma once

#include <cstdint>
#include <filesystem>
#include <memory>
#include <random>
#include <span>
#include <vector>

#include <Eigen/Core>
#include <nlohmann/json.hpp>

#include "dynamics/model.hpp"
#include "dynamics/parameters.hpp"
#include "track/track.hpp"

namespace lipmotion::dynamics {

class ResidualProcess {
 public:
  // Fits the process from pairs of (the model's path, real track) of the same shape; the output's
  // velocity target is `velocity_target` (ρ_v) of the real tracks'.
  static ResidualProcess fit(std::span<const FeatureMatrix> paths, std::span<const FeatureMatrix> real,
                             const ResidualOptions& options, double velocity_target);

  Eigen::Index dim() const { return coefficients_.rows(); }
  int order() const { return static_cast<int>(coefficients_.cols()); }
  // dim x order: column j − 1 is a_kj, the weight of n_{t−j}.
  const Eigen::MatrixXd& coefficients() const { return coefficients_; }
  // σ_k, the innovation's standard deviation per feature.
  const Eigen::VectorXd& innovation() const { return innovation_; }
  // The process's stationary autocovariance of feature k at lags 0 … order.
  Eigen::VectorXd autocovariance(Eigen::Index k) const;

  // The path with a draw of the process added (frames x dim).
  FeatureMatrix apply(const FeatureMatrix& path, std::uint64_t seed) const;
  // A stream that adds the process to `inner`'s frames as they come (no latency of its own).
  std::unique_ptr<FrameStream> wrap(std::unique_ptr<FrameStream> inner, std::uint64_t seed) const;

  nlohmann::json to_json() const;
  static ResidualProcess from_json(const nlohmann::json& json, Eigen::Index dim, const std::filesystem::path& source);

 private:
  friend class ResidualDraws;
  // The Cholesky factors of the stationary covariance of p consecutive values, per feature.
  void prepare_start();

  Eigen::MatrixXd coefficients_;
  Eigen::VectorXd innovation_;
  OutputBounds bounds_;
  std::vector<Eigen::MatrixXd> start_;  // per feature, order x order lower triangular
};

}  // namespace lipmotion::dynamics
