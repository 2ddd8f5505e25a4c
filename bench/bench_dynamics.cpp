// Generation and training speed of the dynamical models at the paper's scale (d = 32, 41
// phones, 25 fps). Run: build/bench/bench_dynamics
#include <random>
#include <vector>

#include <benchmark/benchmark.h>

#include "dynamics/audio_conditioning.hpp"
#include "dynamics/brand.hpp"
#include "dynamics/dpds.hpp"

namespace lipmotion::dynamics {
namespace {

constexpr Eigen::Index kDim = 32;

// Phones with durations of 2-8 frames, as speech at 25 fps.
std::vector<phonetics::PhoneId> speech_phones(std::size_t frames, std::mt19937_64& rng) {
  std::uniform_int_distribution<int> phone(0, static_cast<int>(phonetics::kPhoneCount) - 1), duration(2, 8);
  std::vector<phonetics::PhoneId> phones;
  while (phones.size() < frames)
    phones.insert(phones.end(), static_cast<std::size_t>(duration(rng)), static_cast<phonetics::PhoneId>(phone(rng)));
  phones.resize(frames);
  return phones;
}

LinearChain random_chain(std::mt19937_64& rng) {
  std::uniform_real_distribution<double> a(-0.95, 0.95), value(-1.0, 1.0), variance(0.01, 0.1);
  LinearChain chain;
  chain.reset(kDim);
  chain.a = PhoneMatrix::NullaryExpr(phonetics::kPhoneCount, kDim, [&] { return a(rng); });
  chain.mu = PhoneMatrix::NullaryExpr(phonetics::kPhoneCount, kDim, [&] { return value(rng); });
  chain.nu = PhoneMatrix::NullaryExpr(phonetics::kPhoneCount, kDim, [&] { return value(rng); });
  chain.first_output_var = PhoneMatrix::NullaryExpr(phonetics::kPhoneCount, kDim, [&] { return variance(rng); });
  chain.output_var = chain.first_output_var.row(0).replicate(phonetics::kPhoneCount, 1);
  return chain;
}

// The library's generation hot path: x_t = A x_{t-1} + nu into a preallocated matrix.
void BM_DpdsMeanPath(benchmark::State& state) {
  std::mt19937_64 rng(1);
  const LinearChain chain = random_chain(rng);
  const auto frames = static_cast<std::size_t>(state.range(0));
  const std::vector<phonetics::PhoneId> phones = speech_phones(frames, rng);
  FeatureMatrix out(static_cast<Eigen::Index>(frames), kDim);
  for (auto _ : state) {
    chain.mean_path(phones, out.data());
    benchmark::DoNotOptimize(out.data());
    benchmark::ClobberMemory();
  }
  state.counters["frames/s"] =
      benchmark::Counter(static_cast<double>(frames), benchmark::Counter::kIsIterationInvariantRate);
}
BENCHMARK(BM_DpdsMeanPath)->Arg(1000)->Arg(90000);

// Frame by frame through the stream interface (push one phone, pop one frame).
void BM_DpdsStream(benchmark::State& state) {
  std::mt19937_64 rng(2);
  const LinearChain chain = random_chain(rng);
  const std::vector<phonetics::PhoneId> phones = speech_phones(90000, rng);
  std::vector<double> frame(kDim);
  for (auto _ : state) {
    auto stream = chain.make_stream();
    for (const phonetics::PhoneId p : phones) {
      stream->push(p);
      stream->pop(frame.data());
    }
    benchmark::DoNotOptimize(frame.data());
  }
  state.counters["frames/s"] = benchmark::Counter(90000.0, benchmark::Counter::kIsIterationInvariantRate);
}
BENCHMARK(BM_DpdsStream);

std::vector<track::Track> dpds_tracks(std::size_t count, std::size_t frames, std::mt19937_64& rng) {
  LinearChain chain = random_chain(rng);
  std::vector<track::Track> tracks;
  for (std::size_t i = 0; i < count; ++i) {
    track::Track track;
    track.phones = speech_phones(frames, rng);
    track.features = chain.draw(track.phones, rng);
    tracks.push_back(std::move(track));
  }
  return tracks;
}

// Training on one hour at 25 fps: 1200 tracks of 75 frames (3 s, as GRID), d = 32, 41 phones.
void BM_DpdsTrainOneHour(benchmark::State& state) {
  std::mt19937_64 rng(3);
  const std::vector<track::Track> tracks = dpds_tracks(1200, 75, rng);
  FitOptions options;
  options.threads = 2;
  for (auto _ : state) {
    DpdsModel model;
    model.fit(tracks, options);
    benchmark::DoNotOptimize(&model);
  }
}
BENCHMARK(BM_DpdsTrainOneHour)->Iterations(1)->Unit(benchmark::kSecond)->UseRealTime();

// One evaluation of the training objective (profile over mu, nu, R, Sigma, then the gradient
// with respect to A) on that hour.
void BM_DpdsProfileAndGradient(benchmark::State& state) {
  std::mt19937_64 rng(4);
  const std::vector<track::Track> tracks = dpds_tracks(1200, 75, rng);
  Parents parents;
  for (std::size_t p = 0; p < phonetics::kPhoneCount; ++p) parents[p] = static_cast<phonetics::PhoneId>(p);
  FitOptions options;
  options.threads = 2;
  const DpdsObjective objective(tracks, parents, options);
  DpdsParameters parameters;
  objective.initial_variances(parameters);
  const PhoneMatrix a = PhoneMatrix::Constant(phonetics::kPhoneCount, kDim, 0.5);
  for (auto _ : state) {
    benchmark::DoNotOptimize(objective.profile(a, parameters));
    benchmark::DoNotOptimize(objective.gradient_a(parameters).data());
  }
}
BENCHMARK(BM_DpdsProfileAndGradient)->Unit(benchmark::kMillisecond)->UseRealTime();

// Brand's MLPG (tridiagonal per dimension) for one hour of frames.
void BM_BrandMlpg(benchmark::State& state) {
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> value(-1.0, 1.0), precision(1.0, 50.0);
  DiagonalTrajectoryModel m;
  m.static_mean = PhoneMatrix::NullaryExpr(phonetics::kPhoneCount, kDim, [&] { return value(rng); });
  m.delta_mean = PhoneMatrix::NullaryExpr(phonetics::kPhoneCount, kDim, [&] { return 0.1 * value(rng); });
  m.static_precision = PhoneMatrix::NullaryExpr(phonetics::kPhoneCount, kDim, [&] { return precision(rng); });
  m.delta_precision = PhoneMatrix::NullaryExpr(phonetics::kPhoneCount, kDim, [&] { return precision(rng); });
  const std::vector<phonetics::PhoneId> phones = speech_phones(90000, rng);
  for (auto _ : state) benchmark::DoNotOptimize(TridiagonalTrajectory(m, phones).solve().data());
  state.counters["frames/s"] = benchmark::Counter(90000.0, benchmark::Counter::kIsIterationInvariantRate);
}
BENCHMARK(BM_BrandMlpg)->Unit(benchmark::kMillisecond);

// Random smooth audio features and residuals for `sequences` GRID-length clips.
struct AudioData {
  std::vector<FeatureMatrix> real, path, audio;
  std::vector<std::vector<phonetics::PhoneId>> phones;
};

AudioData random_audio_data(std::size_t sequences, std::mt19937_64& rng) {
  std::normal_distribution<double> normal(0.0, 1.0);
  AudioData d;
  for (std::size_t s = 0; s < sequences; ++s) {
    d.phones.push_back(speech_phones(75, rng));
    d.audio.push_back(FeatureMatrix::NullaryExpr(75, 26, [&] { return normal(rng); }));
    d.path.push_back(FeatureMatrix::NullaryExpr(75, kDim, [&] { return normal(rng); }));
    d.real.push_back(d.path.back() + FeatureMatrix::NullaryExpr(75, kDim, [&] { return normal(rng); }));
  }
  return d;
}

// Learning the audio conditioning from 320 GRID clips (the shipped speaker's training set):
// moments, the cross-validation of λ and the final solves, on the threads given.
void BM_AudioConditioningFit(benchmark::State& state) {
  std::mt19937_64 rng(6);
  const AudioData d = random_audio_data(320, rng);
  std::vector<AudioConditioningSample> samples;
  for (std::size_t i = 0; i < d.real.size(); ++i) samples.push_back({&d.real[i], &d.path[i], d.phones[i], &d.audio[i]});
  for (auto _ : state)
    benchmark::DoNotOptimize(
        AudioConditioning::fit(samples, AudioConditioningOptions{}, "bench", static_cast<unsigned>(state.range(0))));
}
BENCHMARK(BM_AudioConditioningFit)->Arg(1)->Arg(2)->Unit(benchmark::kSecond)->UseRealTime()->Iterations(1);

// Its correction of a minute of frames.
void BM_AudioConditioningCorrection(benchmark::State& state) {
  std::mt19937_64 rng(7);
  const AudioData d = random_audio_data(20, rng);
  std::vector<AudioConditioningSample> samples;
  for (std::size_t i = 0; i < d.real.size(); ++i) samples.push_back({&d.real[i], &d.path[i], d.phones[i], &d.audio[i]});
  const AudioConditioning conditioning = AudioConditioning::fit(samples, AudioConditioningOptions{}, "bench", 0);
  std::normal_distribution<double> normal(0.0, 1.0);
  const FeatureMatrix audio = FeatureMatrix::NullaryExpr(1500, 26, [&] { return normal(rng); });
  const std::vector<phonetics::PhoneId> phones = speech_phones(1500, rng);
  for (auto _ : state) benchmark::DoNotOptimize(conditioning.correction(audio, phones).data());
  state.counters["frames/s"] = benchmark::Counter(1500.0, benchmark::Counter::kIsIterationInvariantRate);
}
BENCHMARK(BM_AudioConditioningCorrection)->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace lipmotion::dynamics
