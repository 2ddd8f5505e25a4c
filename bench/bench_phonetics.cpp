// Phonetics: CMUdict loading.
#include <benchmark/benchmark.h>

#include "phonetics/lexicon.hpp"

namespace {

using namespace lipmotion;

void BM_LoadCmudict(benchmark::State& state) {
  for (auto _ : state) {
    phonetics::Lexicon lexicon = phonetics::Lexicon::load();
    benchmark::DoNotOptimize(lexicon.size());
  }
}
BENCHMARK(BM_LoadCmudict)->Unit(benchmark::kMillisecond);

}  // namespace
