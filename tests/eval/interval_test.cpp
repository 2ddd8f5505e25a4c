// Student t distribution, intervals and paired tests against tabulated and hand-computed values.
#include <cmath>
#include <numbers>
#include <vector>

#include <gtest/gtest.h>

#include "core/error.hpp"
#include "eval/interval.hpp"

namespace lipmotion::eval {
namespace {

TEST(StudentT, QuantilesMatchClosedFormsAndTables) {
  // Closed forms: 1 dof tan(π(p − ½)); 2 dof (2p − 1)√(2 / (4p(1 − p))); 4 dof 2√(q − 1) with
  // q = cos(arccos(√α) / 3) / √α, α = 4p(1 − p).
  const auto four = [](double p) {
    const double alpha = 4.0 * p * (1.0 - p);
    return 2.0 * std::sqrt(std::cos(std::acos(std::sqrt(alpha)) / 3.0) / std::sqrt(alpha) - 1.0);
  };
  for (const double p : {0.6, 0.9, 0.975, 0.995}) {
    EXPECT_NEAR(student_t_quantile(p, 1), std::tan(std::numbers::pi * (p - 0.5)), 1e-11) << p;
    EXPECT_NEAR(student_t_quantile(p, 2), (2 * p - 1) * std::sqrt(2.0 / (4 * p * (1 - p))), 1e-12) << p;
    EXPECT_NEAR(student_t_quantile(p, 4), four(p), 1e-12) << p;
  }
  // Two-sided 95 % critical values from the tables (6 decimals).
  EXPECT_NEAR(student_t_quantile(0.975, 9), 2.262157, 1e-6);
  EXPECT_NEAR(student_t_quantile(0.975, 29), 2.045230, 1e-6);
  EXPECT_NEAR(student_t_quantile(0.975, 1e7), 1.959964, 1e-6);  // the normal's
  EXPECT_NEAR(student_t_quantile(0.025, 9), -2.262157, 1e-6);
  EXPECT_EQ(student_t_quantile(0.5, 3), 0.0);
}

// Golden quantiles to 15 significant digits (R's qt()): the library must give them to within a
// few units in the last place, both tails, and its cdf must invert them.
TEST(StudentT, QuantilesMatchGoldenValues) {
  struct Golden {
    double p, dof, quantile;
  };
  const Golden golden[] = {
      {0.975, 1, 12.7062047361747},  {0.975, 2, 4.30265272974946}, {0.975, 10, 2.22813885198627},
      {0.975, 29, 2.04522964213270}, {0.95, 4, 2.13184678632665},
  };
  for (const Golden& g : golden) {
    EXPECT_NEAR(student_t_quantile(g.p, g.dof), g.quantile, 1e-13 * g.quantile) << g.p << " " << g.dof;
    EXPECT_NEAR(student_t_quantile(1.0 - g.p, g.dof), -g.quantile, 1e-13 * g.quantile) << g.p << " " << g.dof;
    EXPECT_NEAR(student_t_cdf(g.quantile, g.dof), g.p, 1e-14) << g.p << " " << g.dof;
  }
}

TEST(StudentT, CdfMatchesClosedFormsForOneAndTwoDegreesOfFreedom) {
  for (const double t : {-30.0, -3.0, -0.7, 0.0, 0.2, 1.0, 4.5, 100.0}) {
    EXPECT_NEAR(student_t_cdf(t, 1), 0.5 + std::atan(t) / std::numbers::pi, 1e-13) << t;  // Cauchy
    EXPECT_NEAR(student_t_cdf(t, 2), 0.5 + t / (2.0 * std::sqrt(2.0 + t * t)), 1e-13) << t;
  }
  EXPECT_NEAR(student_t_cdf(student_t_quantile(0.9, 7.5), 7.5), 0.9, 1e-12);
}

TEST(Interval, IsTheStudentTIntervalOverTheEstimates) {
  const std::vector<double> values = {1, 2, 3, 4, 5};
  const Interval i = t_interval(values);
  EXPECT_EQ(i.n, 5u);
  EXPECT_DOUBLE_EQ(i.mean, 3.0);
  EXPECT_NEAR(i.sd, std::sqrt(2.5), 1e-14);
  // 3 ± t_{0.975, 4} · √2.5 / √5 = 3 ± 2.7764451051977934 · √0.5
  EXPECT_NEAR(i.low, 3.0 - 2.7764451051977934 * std::sqrt(0.5), 1e-12);
  EXPECT_NEAR(i.high, 3.0 + 2.7764451051977934 * std::sqrt(0.5), 1e-12);
  const Interval wider = t_interval(values, 0.99);
  EXPECT_LT(wider.low, i.low);
}

TEST(PairedTest, HandComputedCase) {
  // Differences −0.1, −0.2, −0.3: mean −0.2, sd 0.1, t = −0.2 / (0.1/√3) = −2√3, 2 dof:
  // p = 2 (0.5 + t / (2√(2 + t²))) = 1 − 2√3/√14; interval −0.2 ± 4.3026527299 · 0.1/√3.
  const std::vector<double> a = {1.0, 2.0, 3.0}, b = {1.1, 2.2, 3.3};
  const PairedTest test = paired_t_test(a, b);
  EXPECT_NEAR(test.difference.mean, -0.2, 1e-14);
  EXPECT_NEAR(test.difference.sd, 0.1, 1e-14);
  EXPECT_NEAR(test.p_value, 1.0 - 2.0 * std::sqrt(3.0) / std::sqrt(14.0), 1e-12);
  EXPECT_NEAR(test.difference.low, -0.2 - 4.302652729749464 * 0.1 / std::sqrt(3.0), 1e-10);
  EXPECT_NEAR(test.difference.high, -0.2 + 4.302652729749464 * 0.1 / std::sqrt(3.0), 1e-10);
  EXPECT_FALSE(test.significant);  // p ≈ 0.074: the interval reaches past 0
  // Ten times the units with the same spread makes it significant.
  std::vector<double> many_a, many_b;
  for (int i = 0; i < 10; ++i)
    for (std::size_t k = 0; k < 3; ++k) many_a.push_back(a[k]), many_b.push_back(b[k]);
  const PairedTest more = paired_t_test(many_a, many_b);
  EXPECT_TRUE(more.significant);
  EXPECT_LT(more.p_value, 0.05);
}

TEST(PairedTest, ConstantDifferences) {
  const std::vector<double> a = {1.0, 2.0, 5.0}, shifted = {1.5, 2.5, 5.5};
  EXPECT_TRUE(paired_t_test(a, shifted).significant);
  EXPECT_EQ(paired_t_test(a, shifted).p_value, 0.0);
  EXPECT_FALSE(paired_t_test(a, a).significant);
  EXPECT_EQ(paired_t_test(a, a).p_value, 1.0);
}

TEST(Interval, RejectsTooFewOrNonFiniteEstimates) {
  EXPECT_THROW(t_interval(std::vector<double>{1.0}), Error);
  EXPECT_THROW(t_interval(std::vector<double>{1.0, NAN}), Error);
  EXPECT_THROW(paired_t_test(std::vector<double>{1.0, 2.0}, std::vector<double>{1.0}), Error);
  EXPECT_THROW(student_t_quantile(1.0, 3), Error);
}

}  // namespace
}  // namespace lipmotion::eval
