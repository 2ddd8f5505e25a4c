// Maximum-likelihood parameter generation (Brand's voice puppetry; Tokuda's MLPG) for
// Δy_t = y_t - y_{t-1}: the trajectory maximising
//   sum_t log N(y_t; m_t, S_t) + sum_{t>=2} log N(Δy_t; δ_t, U_t)          (diagonal), or
//   log N(y_1; m_1, Σ_ss) + sum_{t>=2} log N([y_t; Δy_t]; [m_t; δ_t], Σ_t)    (full covariance).
// Setting the gradient to zero gives a banded SPD system: tridiagonal per dimension in the
// diagonal case (solved in O(dT)), block-tridiagonal with d x d blocks in the full case (O(d^3 T)).
#pragma once

#include <random>
#include <span>
#include <vector>

#include <Eigen/Core>

#include "dynamics/parameters.hpp"

namespace lipmotion::dynamics {

// Per phone: static mean and precision, delta mean and precision (diagonal).
struct DiagonalTrajectoryModel {
  PhoneMatrix static_mean, static_precision, delta_mean, delta_precision;
};

// The tridiagonal system per dimension, factorised as L D L^T (L unit lower bidiagonal):
// pivot[t] = D_t, the eliminated right-hand side z_t, and the coupling E_t = -U_{t+1}^{-1}.
class TridiagonalTrajectory {
 public:
  TridiagonalTrajectory(const DiagonalTrajectoryModel& model, std::span<const phonetics::PhoneId> phones);
  // The most likely trajectory (frames x d).
  FeatureMatrix solve() const;
  // A draw from the trajectory's Gaussian N(solve(), (L D L^T)^{-1}).
  FeatureMatrix sample(std::mt19937_64& rng) const;

 private:
  Eigen::Index frames_, dim_;
  FeatureMatrix pivot_, eliminated_, coupling_;  // coupling row t links t and t + 1
};

// Per phone: mean of [y; Δy] (2d) and precision of the pair (2d x 2d), and the precision of
// the static part alone (d x d, for the first frame).
struct FullTrajectoryModel {
  std::vector<Eigen::VectorXd> mean;
  std::vector<Eigen::MatrixXd> precision;
  std::vector<Eigen::MatrixXd> static_precision;
  std::vector<double> log_det_precision, log_det_static_precision;
};

// The block-tridiagonal system, factorised by block Cholesky.
class BlockTrajectory {
 public:
  BlockTrajectory(const FullTrajectoryModel& model, std::span<const phonetics::PhoneId> phones, Eigen::Index dim);
  FeatureMatrix solve() const;
  FeatureMatrix sample(std::mt19937_64& rng) const;

 private:
  Eigen::Index frames_, dim_;
  std::vector<Eigen::MatrixXd> diagonal_factor_;  // L_tt (lower triangular)
  std::vector<Eigen::MatrixXd> below_factor_;     // L_{t+1,t}
  std::vector<Eigen::VectorXd> eliminated_;       // L^{-1} b
};

}  // namespace lipmotion::dynamics
