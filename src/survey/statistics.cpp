#include "survey/statistics.hpp"

#include <algorithm>
#include <cmath>
#include <numeric>

#include <fmt/format.h>

#include "core/error.hpp"

namespace lipmotion::survey {
namespace {

// log C(n, k) + n log ½: the log probability of k under Binomial(n, ½).
double log_half_binomial_pmf(std::size_t k, std::size_t n) {
  const double nd = static_cast<double>(n), kd = static_cast<double>(k);
  return std::lgamma(nd + 1.0) - std::lgamma(kd + 1.0) - std::lgamma(nd - kd + 1.0) - nd * std::log(2.0);
}

}  // namespace

double normal_two_sided_quantile(double confidence) {
  if (!(confidence > 0.0 && confidence < 1.0))
    throw UsageError(fmt::format("a confidence level lies strictly between 0 and 1, not {}", confidence));
  // Φ(z) = ½ erfc(−z/√2) is increasing: bisection to the last bit is plenty fast and exact.
  const double target = 0.5 + 0.5 * confidence;
  double low = 0.0, high = 40.0;
  for (int step = 0; step < 200 && high - low > 0.0; ++step) {
    const double middle = 0.5 * (low + high);
    if (middle == low || middle == high) break;
    (0.5 * std::erfc(-middle / std::sqrt(2.0)) < target ? low : high) = middle;
  }
  return 0.5 * (low + high);
}

ProportionInterval wilson_interval(std::size_t successes, std::size_t trials, double confidence) {
  if (successes > trials) throw Error(fmt::format("{} successes out of only {} trials", successes, trials));
  ProportionInterval interval;
  interval.successes = successes;
  interval.trials = trials;
  if (trials == 0) return interval;
  const double z = normal_two_sided_quantile(confidence);
  const double n = static_cast<double>(trials);
  const double p = static_cast<double>(successes) / n;
  const double z2 = z * z;
  const double centre = (p + z2 / (2.0 * n)) / (1.0 + z2 / n);
  const double half = z / (1.0 + z2 / n) * std::sqrt(p * (1.0 - p) / n + z2 / (4.0 * n * n));
  interval.proportion = p;
  interval.low = std::max(0.0, centre - half);
  interval.high = std::min(1.0, centre + half);
  // At k = 0 (or n) the bound is exactly 0 (or 1); rounding must not move it off.
  if (successes == 0) interval.low = 0.0;
  if (successes == trials) interval.high = 1.0;
  return interval;
}

double sign_test_p_value(std::size_t k, std::size_t n) {
  if (k > n) throw Error(fmt::format("{} of only {} in a sign test", k, n));
  if (n == 0) return 1.0;
  const std::size_t smaller = std::min(k, n - k);
  // The two tails of a split at (or next to) the middle cover every outcome.
  if (2 * smaller + 1 >= n) return 1.0;
  // Sum the tail from its largest term down, in the log domain relative to that term, so that
  // large n neither overflows C(n, k) nor underflows 2^−n.
  const double largest = log_half_binomial_pmf(smaller, n);
  double tail = 0.0;
  for (std::size_t j = 0; j <= smaller; ++j) tail += std::exp(log_half_binomial_pmf(j, n) - largest);
  return std::min(1.0, 2.0 * std::exp(largest) * tail);
}

std::vector<double> holm_adjusted(std::span<const double> p_values) {
  const std::size_t m = p_values.size();
  std::vector<std::size_t> order(m);
  std::iota(order.begin(), order.end(), std::size_t{0});
  std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return p_values[a] < p_values[b]; });
  std::vector<double> adjusted(m);
  double running = 0.0;  // the adjusted values must not decrease along the sorted order
  for (std::size_t rank = 0; rank < m; ++rank) {
    running = std::max(running, std::min(1.0, static_cast<double>(m - rank) * p_values[order[rank]]));
    adjusted[order[rank]] = running;
  }
  return adjusted;
}

double median(std::vector<double> values) {
  if (values.empty()) return 0.0;
  const std::size_t middle = values.size() / 2;
  std::nth_element(values.begin(), values.begin() + static_cast<std::ptrdiff_t>(middle), values.end());
  const double upper = values[middle];
  if (values.size() % 2 == 1) return upper;
  const double lower = *std::max_element(values.begin(), values.begin() + static_cast<std::ptrdiff_t>(middle));
  return 0.5 * (lower + upper);
}

}  // namespace lipmotion::survey
