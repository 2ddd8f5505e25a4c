// Per phone and dimension, the least-squares regression of each frame on the previous one,
// y_t ~ a y_{t-1} + nu over the frames t >= 2 labelled with the phone: the closed-form fit of
// the AR-HMM with diagonal A, and the starting point of DPDS and SLDS training.
#pragma once

#include <span>

#include "dynamics/parameters.hpp"

namespace lipmotion::dynamics {

struct TransitionMoments {
  TransitionMoments(std::span<const track::Track> tracks, Eigen::Index dim);

  // The exact least-squares a, nu under |a| <= bound (the unconstrained slope clamped: the
  // profile over nu is a concave parabola in a), and the residual variance (floored). Rows of
  // phones without transitions are a = 0, nu = 0, variance = floor.
  void regress(double bound, const Eigen::VectorXd& floor, PhoneMatrix& a, PhoneMatrix& nu,
               PhoneMatrix& residual_var) const;

  std::array<double, phonetics::kPhoneCount> count{};
  PhoneMatrix sum_prev, sum_next, sum_prev_sq, sum_next_sq, sum_cross;
};

}  // namespace lipmotion::dynamics
