// MFCC speed: the analysis alone on 3 s of audio (the length of a GRID clip), its FFT, and decoding
// plus analysis of an embedded clip. The realtime counter is seconds of audio per second of work.
// Run from the repository root: build/bench/bench_audio
#include <filesystem>
#include <random>
#include <vector>

#include <benchmark/benchmark.h>

#include "audio/mfcc.hpp"
#include "audio/real_fft.hpp"
#include "media/audio_decoder.hpp"

namespace lipmotion {
namespace {

constexpr double kSeconds = 3.0;

std::vector<float> speech_like_noise(std::size_t count) {
  std::mt19937 generator(42);
  std::normal_distribution<float> sample(0.0f, 3000.0f);
  std::vector<float> x(count);
  float previous = 0.0f;
  for (float& v : x) v = previous = std::round(0.9f * previous + sample(generator));  // a low-pass tilt, like speech
  return x;
}

void set_realtime(benchmark::State& state, double seconds_per_iteration) {
  state.counters["realtime"] =
      benchmark::Counter(seconds_per_iteration * static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
}

void mfcc_of_three_seconds(benchmark::State& state, const char* kind) {
  const std::vector<float> samples = speech_like_noise(static_cast<std::size_t>(kSeconds * 16000));
  MfccOptions options;
  options.target_kind = ParameterKind::parse(kind);
  const MfccExtractor extractor(options);
  for (auto _ : state) benchmark::DoNotOptimize(extractor.compute(samples));
  set_realtime(state, kSeconds);
}
BENCHMARK_CAPTURE(mfcc_of_three_seconds, MFCC_0, "MFCC_0")->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(mfcc_of_three_seconds, MFCC_0_D_A, "MFCC_0_D_A")->Unit(benchmark::kMicrosecond);

void power_spectrum_512(benchmark::State& state) {
  const RealFft fft(512);
  auto workspace = fft.make_workspace();
  const std::vector<float> frame = speech_like_noise(512);
  std::vector<float> power(257);
  for (auto _ : state) {
    fft.power_spectrum(frame, power, workspace);
    benchmark::DoNotOptimize(power.data());
    benchmark::ClobberMemory();
  }
}
BENCHMARK(power_spectrum_512);

void decode_and_mfcc_of_a_grid_clip(benchmark::State& state) {
  const std::filesystem::path clip = "data/grid_s1/video/bbie9s.mpg";
  if (!std::filesystem::exists(clip)) {
    state.SkipWithError("run from the repository root (needs data/grid_s1/video/bbie9s.mpg)");
    return;
  }
  const MfccOptions options;
  double seconds = 0;
  for (auto _ : state) {
    const AudioClip audio = decode_audio(clip, options.sample_rate);
    benchmark::DoNotOptimize(compute_mfcc(audio, options));
    seconds = audio.duration();
  }
  set_realtime(state, seconds);
}
BENCHMARK(decode_and_mfcc_of_a_grid_clip)->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace lipmotion
