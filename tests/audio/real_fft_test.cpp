#include "audio/real_fft.hpp"

#include <cmath>
#include <complex>
#include <numbers>
#include <random>

#include <gtest/gtest.h>

namespace lipmotion::audio {
namespace {

std::vector<double> naive_power(const std::vector<float>& x) {
  const std::size_t n = x.size();
  std::vector<double> power(n / 2 + 1);
  for (std::size_t k = 0; k <= n / 2; ++k) {
    std::complex<double> sum = 0;
    for (std::size_t t = 0; t < n; ++t) {
      sum += static_cast<double>(x[t]) *
             std::polar(1.0, -2.0 * std::numbers::pi * static_cast<double>(k * t) / static_cast<double>(n));
    }
    power[k] = std::norm(sum);
  }
  return power;
}

class RealFftTest : public ::testing::TestWithParam<std::size_t> {};

TEST_P(RealFftTest, MatchesTheDefinitionOfTheDft) {
  const std::size_t n = GetParam();
  std::mt19937 generator(static_cast<unsigned>(n));
  std::uniform_real_distribution<float> sample(-30000.0f, 30000.0f);
  std::vector<float> x(n);
  for (float& v : x) v = sample(generator);
  const RealFft fft(n);
  auto workspace = fft.make_workspace();
  std::vector<float> power(n / 2 + 1);
  fft.power_spectrum(x, power, workspace);
  const std::vector<double> expected = naive_power(x);
  double peak = 0;
  for (double p : expected) peak = std::max(peak, p);
  for (std::size_t k = 0; k <= n / 2; ++k) EXPECT_NEAR(power[k], expected[k], 1e-5 * peak) << "bin " << k;
}

INSTANTIATE_TEST_SUITE_P(Sizes, RealFftTest, ::testing::Values(2, 4, 8, 16, 64, 400, 512, 1024));

TEST(RealFft, ACosineAtABinFrequencyHasAllItsPowerThere) {
  const std::size_t n = 256;
  std::vector<float> x(n);
  for (std::size_t t = 0; t < n; ++t)
    x[t] = static_cast<float>(std::cos(2.0 * std::numbers::pi * 10.0 * static_cast<double>(t) / n));
  const RealFft fft(n);
  auto workspace = fft.make_workspace();
  std::vector<float> power(n / 2 + 1);
  fft.power_spectrum(x, power, workspace);
  for (std::size_t k = 0; k <= n / 2; ++k) EXPECT_NEAR(power[k], k == 10 ? (n / 2.0) * (n / 2.0) : 0.0, 1e-2) << k;
}

TEST(RealFft, RejectsSizesWithoutASpectrum) {
  EXPECT_THROW(RealFft(1), std::invalid_argument);
  EXPECT_THROW(RealFft(0), std::invalid_argument);
}

TEST(RealFft, CopiesShareThePlanAndGiveTheSameSpectrum) {
  std::vector<float> x(512);
  for (std::size_t t = 0; t < x.size(); ++t) x[t] = static_cast<float>(std::sin(0.3 * static_cast<double>(t * t % 97)));
  const RealFft fft(512);
  const RealFft copy = fft;
  auto first = fft.make_workspace(), second = copy.make_workspace();
  std::vector<float> a(257), b(257);
  fft.power_spectrum(x, a, first);
  copy.power_spectrum(x, b, second);
  EXPECT_EQ(a, b);
}

}  // namespace
}  // namespace lipmotion::audio
