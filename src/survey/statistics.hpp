// The statistics of a forced-choice test: a proportion's confidence interval and the exact
// binomial (sign) test of a preference, both for small counts where normal approximations fail.
#pragma once

#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

namespace lipmotion::survey {

struct ProportionInterval {
  std::size_t successes = 0;
  std::size_t trials = 0;
  double proportion = 0.0;  // successes / trials (0 when there are no trials)
  double low = 0.0;
  double high = 1.0;
};

// Wilson's score interval: the proportions p whose normal test |p̂ − p| ≤ z √(p(1 − p)/n) does
// not reject, which stays inside [0, 1] and keeps its coverage near 0 and 1 (Wald's does not).
// With no trials the interval is all of [0, 1].
ProportionInterval wilson_interval(std::size_t successes, std::size_t trials, double confidence = 0.95);

// Two-sided exact binomial test of "each side equally likely" for k of n: the probability under
// Binomial(n, ½) of a split at least as uneven as the one seen, 2 · P(X ≤ min(k, n − k)) capped
// at 1 (for p = ½ the distribution is symmetric, so this is also the sum of all outcomes no more
// likely than k). 1 when n = 0.
double sign_test_p_value(std::size_t k, std::size_t n);

// Holm's step-down adjustment of a family of p-values (in the given order), which keeps the
// chance of any false rejection at the nominal level without Bonferroni's loss of power.
std::vector<double> holm_adjusted(std::span<const double> p_values);

// The standard normal quantile for a two-sided interval of `confidence` (1.959964 for 95 %).
double normal_two_sided_quantile(double confidence);

// The median of the values (the mean of the two middle ones for an even count); 0 when empty.
double median(std::vector<double> values);

}  // namespace lipmotion::survey
