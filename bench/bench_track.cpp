// Tracks: *.track.csv reading/writing at the size of an hour of 25 fps video with 32 face
// features (90 000 x 32).
#include <filesystem>
#include <random>

#include <benchmark/benchmark.h>

#include "track/track_io.hpp"

namespace {

using namespace lipmotion;

track::Track hour_of_features() {
  track::Track track;
  track.fps = {25, 1};
  std::mt19937 rng(1);
  std::normal_distribution<double> normal(0.0, 1.0);
  track.features.resize(90000, 32);
  for (Eigen::Index i = 0; i < track.features.rows(); ++i) {
    track.phones.push_back(static_cast<phonetics::PhoneId>(i / 4 % phonetics::kPhoneCount));
    for (Eigen::Index k = 0; k < track.features.cols(); ++k) track.features(i, k) = normal(rng);
  }
  return track;
}

const std::filesystem::path& bench_file() {
  static const std::filesystem::path file = std::filesystem::temp_directory_path() / "lipmotion-bench-hour.track.csv";
  return file;
}

void BM_WriteTrack90000x32(benchmark::State& state) {
  const track::Track track = hour_of_features();
  for (auto _ : state) track::write_track(bench_file(), track);
  state.counters["MB"] = static_cast<double>(std::filesystem::file_size(bench_file())) / 1e6;
}
BENCHMARK(BM_WriteTrack90000x32)->Unit(benchmark::kMillisecond);

void BM_ReadTrack90000x32(benchmark::State& state) {
  track::write_track(bench_file(), hour_of_features());
  for (auto _ : state) {
    track::Track track = track::read_track(bench_file());
    benchmark::DoNotOptimize(track.features.data());
  }
  std::filesystem::remove(bench_file());
}
BENCHMARK(BM_ReadTrack90000x32)->Unit(benchmark::kMillisecond);

}  // namespace
