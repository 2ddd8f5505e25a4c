// Wilson intervals, exact sign tests, Holm's adjustment and medians against values computed by
// hand (exact fractions) and published tables.
#include <vector>

#include <gtest/gtest.h>

#include "core/error.hpp"
#include "survey/statistics.hpp"

namespace lipmotion::survey {
namespace {

TEST(NormalQuantile, MatchesTheTabulatedCriticalValues) {
  EXPECT_NEAR(normal_two_sided_quantile(0.95), 1.959963984540054, 1e-12);
  EXPECT_NEAR(normal_two_sided_quantile(0.99), 2.575829303548901, 1e-12);
  EXPECT_NEAR(normal_two_sided_quantile(0.6826894921370859), 1.0, 1e-12);
  EXPECT_THROW(normal_two_sided_quantile(1.0), UsageError);
  EXPECT_THROW(normal_two_sided_quantile(0.0), UsageError);
}

TEST(WilsonInterval, MatchesPublishedValues) {
  // Brown, Cai & DasGupta (2001) and the closed form: 0/10 -> [0, 0.2775], 5/10 -> [0.2366, 0.7634].
  const ProportionInterval none = wilson_interval(0, 10);
  EXPECT_EQ(none.low, 0.0);
  EXPECT_NEAR(none.high, 0.2775327998628892, 1e-12);
  const ProportionInterval half = wilson_interval(5, 10);
  EXPECT_DOUBLE_EQ(half.proportion, 0.5);
  EXPECT_NEAR(half.low, 0.236593090512564, 1e-12);
  EXPECT_NEAR(half.high, 0.7634069094874361, 1e-12);
  // The paper's DPDS, chosen as real in 143 of its 198 appearances (Table 1).
  const ProportionInterval dpds = wilson_interval(143, 198);
  EXPECT_NEAR(dpds.low, 0.6560570407460613, 1e-12);
  EXPECT_NEAR(dpds.high, 0.7799287102198729, 1e-12);
  const ProportionInterval all = wilson_interval(10, 10);
  EXPECT_NEAR(all.low, 0.7224672001371107, 1e-12);
  EXPECT_EQ(all.high, 1.0);
  EXPECT_NEAR(wilson_interval(1, 3).low, 0.06149194472039615, 1e-12);
}

TEST(WilsonInterval, EmptyIsEverythingAndImpossibleCountsAreErrors) {
  const ProportionInterval empty = wilson_interval(0, 0);
  EXPECT_EQ(empty.low, 0.0);
  EXPECT_EQ(empty.high, 1.0);
  EXPECT_THROW(wilson_interval(4, 3), Error);
}

TEST(SignTest, MatchesExactBinomialTails) {
  EXPECT_NEAR(sign_test_p_value(0, 5), 0.0625, 1e-15);  // 2 / 32
  // C(n, k) comes from lgamma: exact to about 1e-15.
  EXPECT_NEAR(sign_test_p_value(1, 10), 0.021484375, 1e-15);  // 2 · 11 / 1024
  EXPECT_NEAR(sign_test_p_value(9, 10), 0.021484375, 1e-15);  // symmetric
  EXPECT_NEAR(sign_test_p_value(2, 10), 0.109375, 1e-14);     // 2 · 56 / 1024
  EXPECT_DOUBLE_EQ(sign_test_p_value(5, 10), 1.0);
  EXPECT_DOUBLE_EQ(sign_test_p_value(3, 7), 1.0);  // the two middle outcomes: capped
  EXPECT_DOUBLE_EQ(sign_test_p_value(0, 0), 1.0);
  EXPECT_THROW(sign_test_p_value(6, 5), Error);
}

TEST(SignTest, ReproducesThePapersTableOneRows) {
  // Decided answers of Table 1 (undecided left out): exact values from integer arithmetic.
  EXPECT_NEAR(sign_test_p_value(5, 59) / 1.9067358802971057e-11, 1.0, 1e-9);   // Brand 5 vs DPDS 54
  EXPECT_NEAR(sign_test_p_value(4, 59) / 1.6979681549678105e-12, 1.0, 1e-9);   // Brand 4 vs reality 55
  EXPECT_NEAR(sign_test_p_value(36, 45) / 6.57466324582856e-05, 1.0, 1e-9);    // Brand 36 vs SLDS 9
  EXPECT_NEAR(sign_test_p_value(29, 55), 0.7877061896700435, 1e-12);           // DPDS 29 vs reality 26
  EXPECT_NEAR(sign_test_p_value(60, 61) / 5.377642775528102e-17, 1.0, 1e-9);   // DPDS 60 vs SLDS 1
  EXPECT_NEAR(sign_test_p_value(58, 61) / 3.2857397358476703e-14, 1.0, 1e-9);  // reality 58 vs SLDS 3
}

TEST(SignTest, StaysAccurateForLargeCounts) {
  EXPECT_NEAR(sign_test_p_value(400, 1000) / 2.7284641560660184e-10, 1.0, 1e-8);
  EXPECT_DOUBLE_EQ(sign_test_p_value(500, 1000), 1.0);
  // 2^-4999 underflows to 0: it must come out as 0, not NaN.
  EXPECT_EQ(sign_test_p_value(0, 5000), 0.0);
}

TEST(HolmAdjustment, StepsDownAndStaysMonotone) {
  const std::vector<double> p = {0.01, 0.04, 0.03, 0.5};
  // Sorted 0.01, 0.03, 0.04, 0.5 times 4, 3, 2, 1: 0.04, 0.09, 0.08 -> 0.09 (monotone), 0.5.
  const std::vector<double> adjusted = holm_adjusted(p);
  ASSERT_EQ(adjusted.size(), 4u);
  EXPECT_NEAR(adjusted[0], 0.04, 1e-15);
  EXPECT_NEAR(adjusted[2], 0.09, 1e-15);
  EXPECT_NEAR(adjusted[1], 0.09, 1e-15);
  EXPECT_NEAR(adjusted[3], 0.5, 1e-15);
  EXPECT_EQ(holm_adjusted(std::vector<double>{0.6, 0.7}), (std::vector<double>{1.0, 1.0}));
  EXPECT_TRUE(holm_adjusted(std::vector<double>{}).empty());
}

TEST(Median, OddEvenAndEmpty) {
  EXPECT_EQ(median({3.0, 1.0, 2.0}), 2.0);
  EXPECT_EQ(median({4.0, 1.0, 3.0, 2.0}), 2.5);
  EXPECT_EQ(median({}), 0.0);
}

}  // namespace
}  // namespace lipmotion::survey
