// The aligner's kernels on a GRID-sized problem: a six-word sentence graph (variants, sp and
// optional silences) over 300 frames (3 s) of 39-dimensional features, 8 Gaussians per state.
#include <random>

#include <benchmark/benchmark.h>

#include "align/acoustic_model.hpp"
#include "align/emissions.hpp"
#include "align/features.hpp"
#include "align/graph.hpp"
#include "align/hmm_algorithms.hpp"
#include "align/streaming_recognizer.hpp"

namespace {

using namespace lipmotion;
using namespace lipmotion::align;

struct Problem {
  AcousticModel model;
  HmmGraph graph;
  RowMatrix features;
  Problem() {
    constexpr int D = 39;
    std::mt19937 rng(7);
    std::normal_distribution<double> normal;
    model = AcousticModel::prototype(Eigen::VectorXd::Zero(D), Eigen::VectorXd::Ones(D),
                                     Eigen::VectorXd::Constant(D, 0.01));
    for (DiagonalGmm& g : model.states) {
      g.weights = Eigen::VectorXd::Constant(8, 1.0 / 8);
      g.means = RowMatrix::NullaryExpr(8, D, [&]() { return normal(rng); });
      g.variances = RowMatrix::Constant(8, D, 1.0);
    }
    // "place green with q seven again": P L EY S / G R IY N / W IH TH (W IH DH) / K Y UW / S EH V AH N / AH G EH N (AH
    // G EY N)
    const std::vector<std::vector<std::vector<phonetics::PhoneId>>> words = {
        {{26, 20, 12, 28}}, {{14, 27, 17, 22}},    {{35, 16, 31}, {35, 16, 9}},
        {{19, 36, 33}},     {{28, 10, 34, 2, 22}}, {{2, 14, 10, 22}, {2, 14, 12, 22}}};
    graph = build_sentence_graph(model, words);
    features = RowMatrix::NullaryExpr(300, D, [&]() { return normal(rng); });
  }
};

const Problem& problem() {
  static const Problem p;
  return p;
}

void BM_Emissions(benchmark::State& state) {
  const Problem& p = problem();
  const StateScorer scorer(p.model);
  Emissions emissions;
  for (auto _ : state) {
    compute_emissions(scorer, p.graph, p.features, emissions);
    benchmark::DoNotOptimize(emissions.state_log_likelihood.data());
  }
  state.counters["frames/s"] =
      benchmark::Counter(static_cast<double>(p.features.rows()) * state.iterations(), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_Emissions)->Unit(benchmark::kMicrosecond);

void BM_ForwardBackward(benchmark::State& state) {
  const Problem& p = problem();
  Emissions emissions;
  compute_emissions(StateScorer(p.model), p.graph, p.features, emissions);
  ForwardBackwardWorkspace ws;
  for (auto _ : state) {
    benchmark::DoNotOptimize(forward(p.graph, emissions, ws.alpha));
    backward(p.graph, emissions, ws.beta);
    benchmark::DoNotOptimize(ws.beta.data());
  }
  state.counters["nodes"] = p.graph.node_count();
  state.counters["frames/s"] =
      benchmark::Counter(static_cast<double>(p.features.rows()) * state.iterations(), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_ForwardBackward)->Unit(benchmark::kMicrosecond);

void BM_Viterbi(benchmark::State& state) {
  const Problem& p = problem();
  Emissions emissions;
  compute_emissions(StateScorer(p.model), p.graph, p.features, emissions);
  ViterbiWorkspace ws;
  for (auto _ : state) benchmark::DoNotOptimize(viterbi(p.graph, emissions, ws).log_prob);
  state.counters["frames/s"] =
      benchmark::Counter(static_cast<double>(p.features.rows()) * state.iterations(), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_Viterbi)->Unit(benchmark::kMicrosecond);

void BM_PhoneLoopViterbi(benchmark::State& state) {
  const Problem& p = problem();
  const HmmGraph loop = build_phone_loop(p.model);
  Emissions emissions;
  compute_emissions(StateScorer(p.model), loop, p.features, emissions);
  ViterbiWorkspace ws;
  for (auto _ : state) benchmark::DoNotOptimize(viterbi(loop, emissions, ws).log_prob);
  state.counters["frames/s"] =
      benchmark::Counter(static_cast<double>(p.features.rows()) * state.iterations(), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_PhoneLoopViterbi)->Unit(benchmark::kMicrosecond);

// The live path's per-frame step on the same model (phone loop, 8 Gaussians per state): 10 ms
// of audio in, its MFCC frame (with the causal mean), the frame's emissions and one streaming
// Viterbi step with partial traceback, the score check over its window (the model given the
// shipped model's training score statistics, so that the check runs); the lag bound (frames) as
// the argument. Real time needs well under 10 ms per step.
void BM_ListenFrame(benchmark::State& state) {
  AcousticModel model = problem().model;
  model.scores = ScoreStatistics{-61.6, 2.14, -70.0, -55.0, 320};
  StreamingRecognizerOptions options;
  options.max_lag_frames = static_cast<int>(state.range(0));
  StreamingRecognizer recognizer(model, default_feature_options(true), options);
  std::mt19937 rng(3);
  std::normal_distribution<float> noise(0.0f, 1000.0f);
  std::vector<float> audio(160 * 1000);
  for (float& sample : audio) sample = std::round(noise(rng));
  std::vector<LivePhone> phones;
  phones.reserve(1024);
  std::size_t at = 0;
  for (auto _ : state) {
    recognizer.push({audio.data() + at, 160}, phones);
    at = (at + 160) % audio.size();
    if (phones.size() > 1000) phones.clear();
  }
  state.counters["frames/s"] = benchmark::Counter(static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
  state.counters["forced/frame"] =
      static_cast<double>(recognizer.forced_decisions()) / static_cast<double>(recognizer.frames());
  if (!recognizer.score_check_enabled()) state.SkipWithError("the score check is off");
}
BENCHMARK(BM_ListenFrame)->Arg(10)->Arg(20)->Arg(40)->Unit(benchmark::kMicrosecond);

}  // namespace
