#include "eval/interval.hpp"

#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include <boost/math/distributions/students_t.hpp>

#include "core/error.hpp"

namespace lipmotion::eval {
namespace {

// Boost.Math's Student t, returning infinity where a quantile overflows (p within rounding of 1
// for few degrees of freedom) instead of throwing.
using TPolicy =
    boost::math::policies::policy<boost::math::policies::overflow_error<boost::math::policies::errno_on_error>>;
using StudentT = boost::math::students_t_distribution<double, TPolicy>;

double mean_of(std::span<const double> values) {
  double sum = 0.0;
  for (const double v : values) sum += v;
  return sum / static_cast<double>(values.size());
}

}  // namespace

double student_t_cdf(double t, double dof) {
  if (!(dof > 0.0)) throw Error("Student t: degrees of freedom must be positive");
  if (std::isinf(t)) return t > 0.0 ? 1.0 : 0.0;
  if (std::isnan(t)) return std::numeric_limits<double>::quiet_NaN();
  return boost::math::cdf(StudentT(dof), t);
}

double student_t_quantile(double p, double dof) {
  if (!(p > 0.0 && p < 1.0)) throw Error("Student t quantile: probability must lie in (0, 1)");
  if (!(dof > 0.0)) throw Error("Student t: degrees of freedom must be positive");
  return boost::math::quantile(StudentT(dof), p);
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
