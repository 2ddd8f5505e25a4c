// The work behind `lipmotion listen`: speech audio in (raw 16-bit PCM on standard input, or a
// media file fed through the same streaming path), the recognised phones out as
// "START END PHONE" lines (what `lipmotion stream` reads), each written and flushed as soon as
// the streaming recogniser has decided it (docs/ANIMATE.md, "Live from a microphone").
#pragma once

#include <cstdint>
#include <filesystem>
#include <memory>
#include <optional>
#include <ostream>
#include <span>
#include <string>
#include <vector>

#include "align/streaming_recognizer.hpp"
#include "media/stream_resampler.hpp"

namespace lipmotion::align {

struct ListenTask {
  std::filesystem::path model;  // default_aligner_path() when empty
  std::filesystem::path input;  // a media file instead of PCM on standard input
  // The rate of the PCM on standard input (default 16000 Hz); resampled to the model's rate
  // when they differ. Not with `input`, whose file carries its own rate.
  std::optional<int> rate;
  StreamingRecognizerOptions recognizer;
  std::filesystem::path report;  // optional JSON: every phone with the audio time it was decided at
  void validate() const;         // UsageError
};

struct ListenSummary {
  std::int64_t frames = 0;
  std::int64_t forced_decisions = 0;
  std::int64_t digital_silence_frames = 0;
  std::int64_t refused_phones = 0;  // SIL lines written for phones the score check refused
  double audio_seconds = 0.0;
  double cpu_seconds = 0.0;  // of the whole run: decoding, features, recognition, output
  std::vector<LivePhone> phones;
};

// The streaming recogniser fed 16-bit samples at any rate, resampled to the model's as they
// come: what `listen` and the C library's PCM input share.
class PcmRecognizer {
 public:
  // `input_rate` in Hz (StreamResampler's range when it differs from the model's).
  PcmRecognizer(const AcousticModel& model, const audio::MfccOptions& features,
                const StreamingRecognizerOptions& options, int input_rate);
  ~PcmRecognizer();
  // Samples in 16-bit units; appends the phones they decide (StreamingRecognizer::push).
  void push(std::span<const float> samples, std::vector<LivePhone>& phones);
  void push(std::span<const std::int16_t> samples, std::vector<LivePhone>& phones);
  // End of input: the samples the resampler held back, then the remaining phones.
  void finish(std::vector<LivePhone>& phones);
  const StreamingRecognizer& recognizer() const { return recognizer_; }

 private:
  StreamingRecognizer recognizer_;
  std::unique_ptr<media::StreamResampler> resampler_;
  std::vector<float> converted_, resampled_;
};

// One output line without its newline: "START END PHONE", seconds with up to 6 decimals.
std::string phone_line(const phonetics::PhoneInterval& phone);

// Reads the audio (from `input_fd` unless task.input is set) and writes each decided phone's
// line to `out`, flushed at once. Error for unreadable input, a PCM stream that ends inside a
// sample, or a model that cannot be loaded; empty input writes nothing.
ListenSummary run_listen(const ListenTask& task, int input_fd, std::ostream& out);

}  // namespace lipmotion::align
