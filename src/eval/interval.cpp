#include "eval/interval.hpp"

#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include "core/error.hpp"

namespace lipmotion::eval {
namespace {

// Continued fraction of the regularised incomplete beta function (modified Lentz's method, as
// in Numerical Recipes' betacf); converges quickly for x < (a + 1) / (a + b + 2).
double beta_continued_fraction(double a, double b, double x) {
  constexpr double kTiny = 1e-300;
  constexpr double kEpsilon = 1e-16;
  const double qab = a + b, qap = a + 1.0, qam = a - 1.0;
  double c = 1.0;
  double d = 1.0 - qab * x / qap;
  if (std::abs(d) < kTiny) d = kTiny;
  d = 1.0 / d;
  double h = d;
  for (int m = 1; m <= 10000; ++m) {
    const double m2 = 2.0 * m;
    double aa = m * (b - m) * x / ((qam + m2) * (a + m2));
    d = 1.0 + aa * d;
    if (std::abs(d) < kTiny) d = kTiny;
    c = 1.0 + aa / c;
    if (std::abs(c) < kTiny) c = kTiny;
    d = 1.0 / d;
    h *= d * c;
    aa = -(a + m) * (qab + m) * x / ((a + m2) * (qap + m2));
    d = 1.0 + aa * d;
    if (std::abs(d) < kTiny) d = kTiny;
    c = 1.0 + aa / c;
    if (std::abs(c) < kTiny) c = kTiny;
    d = 1.0 / d;
    const double step = d * c;
    h *= step;
    if (std::abs(step - 1.0) < kEpsilon) break;
  }
  return h;
}

// I_x(a, b).
double regularised_incomplete_beta(double a, double b, double x) {
  if (x <= 0.0) return 0.0;
  if (x >= 1.0) return 1.0;
  const double log_front = std::lgamma(a + b) - std::lgamma(a) - std::lgamma(b) + a * std::log(x) + b * std::log1p(-x);
  const double front = std::exp(log_front);
  if (x < (a + 1.0) / (a + b + 2.0)) return front * beta_continued_fraction(a, b, x) / a;
  return 1.0 - front * beta_continued_fraction(b, a, 1.0 - x) / b;
}

double mean_of(std::span<const double> values) {
  double sum = 0.0;
  for (const double v : values) sum += v;
  return sum / static_cast<double>(values.size());
}

}  // namespace

double student_t_cdf(double t, double dof) {
  if (!(dof > 0.0)) throw Error("Student t: degrees of freedom must be positive");
  if (std::isinf(t)) return t > 0.0 ? 1.0 : 0.0;
  // P(|T| > |t|) = I_{dof / (dof + t²)}(dof / 2, 1 / 2).
  const double two_tailed = regularised_incomplete_beta(0.5 * dof, 0.5, dof / (dof + t * t));
  return t > 0.0 ? 1.0 - 0.5 * two_tailed : 0.5 * two_tailed;
}

double student_t_quantile(double p, double dof) {
  if (!(p > 0.0 && p < 1.0)) throw Error("Student t quantile: probability must lie in (0, 1)");
  if (p < 0.5) return -student_t_quantile(1.0 - p, dof);
  if (p == 0.5) return 0.0;
  // Bracket, then bisect: the cdf is monotone, and a hundred or so steps reach full precision.
  double low = 0.0, high = 1.0;
  while (student_t_cdf(high, dof) < p) {
    low = high;
    high *= 2.0;
    if (high > 1e300) return std::numeric_limits<double>::infinity();
  }
  for (int i = 0; i < 200 && high - low > 1e-15 * high; ++i) {
    const double middle = 0.5 * (low + high);
    (student_t_cdf(middle, dof) < p ? low : high) = middle;
  }
  return 0.5 * (low + high);
}

Interval t_interval(std::span<const double> values, double confidence) {
  if (values.size() < 2) throw Error("a confidence interval needs at least two estimates");
  if (!(confidence > 0.0 && confidence < 1.0)) throw Error("confidence must lie in (0, 1)");
  for (const double v : values)
    if (!std::isfinite(v)) throw Error("a confidence interval needs finite estimates");
  Interval interval;
  interval.n = values.size();
  interval.mean = mean_of(values);
  double squares = 0.0;
  for (const double v : values) squares += (v - interval.mean) * (v - interval.mean);
  const double n = static_cast<double>(values.size());
  interval.sd = std::sqrt(squares / (n - 1.0));
  const double half_width = student_t_quantile(0.5 * (1.0 + confidence), n - 1.0) * interval.sd / std::sqrt(n);
  interval.low = interval.mean - half_width;
  interval.high = interval.mean + half_width;
  return interval;
}

PairedTest paired_t_test(std::span<const double> a, std::span<const double> b, double confidence) {
  if (a.size() != b.size()) throw Error("paired test: the two samples differ in length");
  std::vector<double> differences(a.size());
  for (std::size_t i = 0; i < a.size(); ++i) differences[i] = a[i] - b[i];
  PairedTest test;
  test.difference = t_interval(differences, confidence);
  const Interval& d = test.difference;
  const double n = static_cast<double>(d.n);
  if (d.sd > 0.0) {
    const double t = d.mean / (d.sd / std::sqrt(n));
    test.p_value = 2.0 * student_t_cdf(-std::abs(t), n - 1.0);
  } else {
    // Every unit differs by the same amount: certainly different unless that amount is 0.
    test.p_value = d.mean == 0.0 ? 1.0 : 0.0;
  }
  test.significant = d.low > 0.0 || d.high < 0.0;
  return test;
}

}  // namespace lipmotion::eval
