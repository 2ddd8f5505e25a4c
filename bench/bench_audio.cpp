// MFCC speed: the analysis alone on 3 s of audio (the length of a GRID clip), its FFT (against FFTWs), and decoding
// plus analysis of an embedded clip. The realtime counter is seconds of audio per second of work.
// Run from the repository root: build/bench/bench_audio
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <random>
#include <span>
#include <vector>

#include <benchmark/benchmark.h>
#include <fftw3.h>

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
  audio::MfccOptions options;
  options.target_kind = audio::ParameterKind::parse(kind);
  const audio::MfccExtractor extractor(options);
  for (auto _ : state) benchmark::DoNotOptimize(extractor.compute(samples));
  set_realtime(state, kSeconds);
}
BENCHMARK_CAPTURE(mfcc_of_three_seconds, MFCC_0, "MFCC_0")->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(mfcc_of_three_seconds, MFCC_0_D_A, "MFCC_0_D_A")->Unit(benchmark::kMicrosecond);

// RealFft (src/audio/real_fft.hpp: FFTW in single precision, an FFTW_ESTIMATE plan, the frame
// copied into its aligned buffer) beside FFTW with an FFTW_MEASURE plan on its own buffers, which is
// what a timed plan would buy at the cost of run-to-run bits; counters give each one's largest
// error, relative to the frame's largest power, against FFTW in double precision.
double largest_relative_error(std::span<const float> power, const std::vector<double>& exact) {
  double largest = 0.0, scale = 0.0;
  for (const double p : exact) scale = std::max(scale, p);
  for (std::size_t k = 0; k < exact.size(); ++k) largest = std::max(largest, std::abs(power[k] - exact[k]) / scale);
  return largest;
}

std::vector<double> exact_power_512(const std::vector<float>& frame) {
  std::vector<double> in(frame.begin(), frame.end());
  std::vector<fftw_complex> out(257);
  const fftw_plan plan = fftw_plan_dft_r2c_1d(512, in.data(), out.data(), FFTW_ESTIMATE);
  fftw_execute(plan);
  fftw_destroy_plan(plan);
  std::vector<double> power(257);
  for (std::size_t k = 0; k < power.size(); ++k) power[k] = out[k][0] * out[k][0] + out[k][1] * out[k][1];
  return power;
}

void power_spectrum_512(benchmark::State& state) {
  const audio::RealFft fft(512);
  auto workspace = fft.make_workspace();
  const std::vector<float> frame = speech_like_noise(512);
  std::vector<float> power(257);
  for (auto _ : state) {
    fft.power_spectrum(frame, power, workspace);
    benchmark::DoNotOptimize(power.data());
    benchmark::ClobberMemory();
  }
  state.counters["max_rel_error"] = largest_relative_error(power, exact_power_512(frame));
}
BENCHMARK(power_spectrum_512);

void power_spectrum_512_fftw(benchmark::State& state) {
  const std::vector<float> frame = speech_like_noise(512);
  std::vector<float> in(frame);
  fftwf_complex* out = fftwf_alloc_complex(257);
  const fftwf_plan plan = fftwf_plan_dft_r2c_1d(512, in.data(), out, FFTW_MEASURE);
  std::copy(frame.begin(), frame.end(), in.begin());  // planning with FFTW_MEASURE overwrites the input
  std::vector<float> power(257);
  for (auto _ : state) {
    fftwf_execute(plan);
    for (std::size_t k = 0; k < power.size(); ++k) power[k] = out[k][0] * out[k][0] + out[k][1] * out[k][1];
    benchmark::DoNotOptimize(power.data());
    benchmark::ClobberMemory();
  }
  state.counters["max_rel_error"] = largest_relative_error(power, exact_power_512(frame));
  fftwf_destroy_plan(plan);
  fftwf_free(out);
}
BENCHMARK(power_spectrum_512_fftw);

void decode_and_mfcc_of_a_grid_clip(benchmark::State& state) {
  const std::filesystem::path clip = "data/grid_s1/video/bbie9s.mpg";
  if (!std::filesystem::exists(clip)) {
    state.SkipWithError("run from the repository root (needs data/grid_s1/video/bbie9s.mpg)");
    return;
  }
  const audio::MfccOptions options;
  double seconds = 0;
  for (auto _ : state) {
    const media::AudioClip audio = media::decode_audio(clip, options.sample_rate);
    benchmark::DoNotOptimize(audio::compute_mfcc(audio, options));
    seconds = audio.duration();
  }
  set_realtime(state, seconds);
}
BENCHMARK(decode_and_mfcc_of_a_grid_clip)->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace lipmotion
