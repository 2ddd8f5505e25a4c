#include "dynamics/regression.hpp"

#include <algorithm>

namespace lipmotion::dynamics {

TransitionMoments::TransitionMoments(std::span<const track::Track> tracks, Eigen::Index dim) {
  const auto rows = static_cast<Eigen::Index>(phonetics::kPhoneCount);
  for (PhoneMatrix* table : {&sum_prev, &sum_next, &sum_prev_sq, &sum_next_sq, &sum_cross})
    *table = PhoneMatrix::Zero(rows, dim);
  for (const track::Track& track : tracks) {
    for (Eigen::Index t = 1; t < track.features.rows(); ++t) {
      const phonetics::PhoneId p = track.phones[static_cast<std::size_t>(t)];
      const auto prev = track.features.row(t - 1).array();
      const auto next = track.features.row(t).array();
      count[p] += 1.0;
      sum_prev.row(p).array() += prev;
      sum_next.row(p).array() += next;
      sum_prev_sq.row(p).array() += prev.square();
      sum_next_sq.row(p).array() += next.square();
      sum_cross.row(p).array() += prev * next;
    }
  }
}

void TransitionMoments::regress(double bound, const Eigen::VectorXd& floor, PhoneMatrix& a, PhoneMatrix& nu,
                                PhoneMatrix& residual_var) const {
  const Eigen::Index d = sum_prev.cols();
  a = PhoneMatrix::Zero(sum_prev.rows(), d);
  nu = PhoneMatrix::Zero(sum_prev.rows(), d);
  residual_var = floor.transpose().replicate(sum_prev.rows(), 1);
  for (std::size_t p = 0; p < phonetics::kPhoneCount; ++p) {
    const double n = count[p];
    if (n == 0.0) continue;
    const auto row = static_cast<Eigen::Index>(p);
    for (Eigen::Index k = 0; k < d; ++k) {
      const double mean_prev = sum_prev(row, k) / n;
      const double mean_next = sum_next(row, k) / n;
      const double sxx = std::max(0.0, sum_prev_sq(row, k) / n - mean_prev * mean_prev);
      const double sxy = sum_cross(row, k) / n - mean_prev * mean_next;
      const double syy = std::max(0.0, sum_next_sq(row, k) / n - mean_next * mean_next);
      const double slope = sxx > 1e-12 * (syy + 1e-300) ? std::clamp(sxy / sxx, -bound, bound) : 0.0;
      a(row, k) = slope;
      nu(row, k) = mean_next - slope * mean_prev;
      residual_var(row, k) = std::max(floor[k], syy - 2.0 * slope * sxy + slope * slope * sxx);
    }
  }
}

}  // namespace lipmotion::dynamics
