// Decoding speed on an embedded GRID clip (MPEG-1 video 360x288 at 25 fps, MP2 44.1 kHz stereo):
// every video frame to RGB, and the sound to 16 kHz mono. Run from the repository root.
#include <filesystem>

#include <benchmark/benchmark.h>

#include "media/audio_decoder.hpp"
#include "media/video_decoder.hpp"

namespace lipmotion {
namespace {

const std::filesystem::path kClip = "data/grid_s1/video/bbie9s.mpg";

bool have_clip(benchmark::State& state) {
  if (std::filesystem::exists(kClip)) return true;
  state.SkipWithError("run from the repository root (needs data/grid_s1/video/bbie9s.mpg)");
  return false;
}

void video_frames_to_rgb(benchmark::State& state) {
  if (!have_clip(state)) return;
  std::int64_t frames = 0;
  for (auto _ : state) {
    media::VideoDecoder decoder(kClip);
    media::VideoFrame frame;
    while (decoder.next_frame(frame)) ++frames;
    benchmark::DoNotOptimize(frame.rgb.data());
  }
  state.counters["frames"] = benchmark::Counter(static_cast<double>(frames), benchmark::Counter::kIsRate);
}
BENCHMARK(video_frames_to_rgb)->Unit(benchmark::kMillisecond);

void audio_to_16k_mono(benchmark::State& state) {
  if (!have_clip(state)) return;
  for (auto _ : state) benchmark::DoNotOptimize(media::decode_audio(kClip, 16000));
}
BENCHMARK(audio_to_16k_mono)->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace lipmotion
