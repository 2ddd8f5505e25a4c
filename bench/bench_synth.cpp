// Speech synthesis: eSpeak NG speaking a 95-word paragraph (31.7 s of speech, the text of
// tests/synth/paragraph.txt) with its phoneme events turned into the alignment, in memory; the
// counter is seconds of speech made per second.
#include <benchmark/benchmark.h>

#include "synth/speech.hpp"

namespace {

using namespace lipmotion;

void BM_SynthesizeParagraph(benchmark::State& state) {
  const std::string text =
      "The quick brown fox jumps over the lazy dog. Animators and game developers want one "
      "command from speech or text to an animation. This sentence, and the ones around it, give"
      " eSpeak enough words to measure how fast text becomes sound and phones, and how fast "
      "those phones become face parameters, frame by frame, as they arrive. Bin blue at F two "
      "now. Place red with G nine soon. Set white by A four please. Lay green in U seven again."
      " The last sentence ends here, after about one hundred words of ordinary English text.";
  double speech_seconds = 0.0;
  for (auto _ : state) {
    const synth::Speech speech = synth::synthesize(text, {});
    speech_seconds += speech.alignment.duration;
    benchmark::DoNotOptimize(speech.samples.data());
  }
  state.counters["x_real_time"] = benchmark::Counter(speech_seconds, benchmark::Counter::kIsRate);
}
BENCHMARK(BM_SynthesizeParagraph)->Unit(benchmark::kMillisecond);

}  // namespace
