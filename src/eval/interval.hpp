// Confidence intervals of the true error from a few independent estimates (one per fold), as the
// paper's Figure 4 error bars: Student's t over the fold means, and paired differences between
// models with their own intervals (the paper's claim is "not statistically significantly
// different", which is a statement about these differences).
#pragma once

#include <cstddef>
#include <span>

namespace lipmotion::eval {

// P(T <= t) for Student's t with `dof` degrees of freedom (dof > 0).
double student_t_cdf(double t, double dof);
// The t with P(T <= t) = p, for p in (0, 1).
double student_t_quantile(double p, double dof);

struct Interval {
  std::size_t n = 0;  // estimates
  double mean = 0.0;
  double sd = 0.0;   // sample standard deviation (n - 1 in the denominator)
  double low = 0.0;  // mean ± t_{(1+confidence)/2, n-1} · sd / √n
  double high = 0.0;
};

// At least two finite values; Error otherwise.
Interval t_interval(std::span<const double> values, double confidence = 0.95);

struct PairedTest {
  Interval difference;       // of a − b, unit by unit
  double p_value = 1.0;      // two-sided paired t-test of "no difference"
  bool significant = false;  // the interval excludes 0 (p < 1 − confidence)
};

// a[i] and b[i] come from the same unit (fold or sequence); same length, at least two.
PairedTest paired_t_test(std::span<const double> a, std::span<const double> b, double confidence = 0.95);

}  // namespace lipmotion::eval
