// The discriminator (eval/discriminator.hpp) at the size of GRID s1's fixed split: 80 real and 80
// generated tracks of 75 frames and 32 features, all six window measures and one at a time, and
// the window measures of one track alone.
#include <random>
#include <vector>

#include <benchmark/benchmark.h>

#include "eval/discriminator.hpp"

namespace {

using namespace lipmotion;

// AR(1) tracks; `smoothing` makes the generated ones move less, so that the classifier has work.
std::vector<FeatureMatrix> tracks(std::uint64_t seed, double smoothing) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> normal(0.0, 1.0);
  std::vector<FeatureMatrix> out;
  for (int i = 0; i < 80; ++i) {
    FeatureMatrix y(75, 32);
    Eigen::RowVectorXd state = Eigen::RowVectorXd::Zero(32);
    for (Eigen::Index t = 0; t < y.rows(); ++t) {
      for (Eigen::Index k = 0; k < y.cols(); ++k) state[k] = smoothing * state[k] + normal(rng);
      y.row(t) = state;
    }
    out.push_back(y);
  }
  return out;
}

void BM_Discriminate80x75x32(benchmark::State& state) {
  const auto real = tracks(1, 0.7), generated = tracks(2, 0.8);
  eval::DiscriminatorOptions options;
  for (auto _ : state) benchmark::DoNotOptimize(eval::discriminate(real, generated, options).auc.mean);
}
BENCHMARK(BM_Discriminate80x75x32)->Unit(benchmark::kMillisecond);

void BM_DiscriminateByEachMeasure80x75x32(benchmark::State& state) {
  const auto real = tracks(1, 0.7), generated = tracks(2, 0.8);
  for (auto _ : state)
    for (const eval::WindowMeasure measure : eval::kWindowMeasures) {
      eval::DiscriminatorOptions options;
      options.measures = {measure};
      benchmark::DoNotOptimize(eval::discriminate(real, generated, options).auc.mean);
    }
}
BENCHMARK(BM_DiscriminateByEachMeasure80x75x32)->Unit(benchmark::kMillisecond);

void BM_WindowFeatures75x32(benchmark::State& state) {
  const auto real = tracks(1, 0.7);
  const eval::DiscriminatorOptions options;
  for (auto _ : state) benchmark::DoNotOptimize(eval::window_features(real.front(), options).sum());
}
BENCHMARK(BM_WindowFeatures75x32)->Unit(benchmark::kMicrosecond);

}  // namespace
