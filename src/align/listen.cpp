#include "align/listen.hpp"

#include <unistd.h>

#include <array>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <ctime>
#include <memory>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "align/tasks.hpp"
#include "core/atomic_file.hpp"
#include "core/error.hpp"
#include "core/log.hpp"
#include "media/audio_decoder.hpp"
#include "media/stream_resampler.hpp"

namespace lipmotion::align {
namespace fs = std::filesystem;

void ListenTask::validate() const {
  recognizer.validate();
  if (rate && !input.empty())
    throw UsageError("--rate is for raw PCM on standard input; a --input file carries its own rate");
  if (rate && (*rate < 8000 || *rate > 384000))
    throw UsageError(fmt::format("--rate must be 8000 to 384000 Hz, not {}", *rate));
  if (!report.empty()) ensure_not_an_input(report, {model.empty() ? default_aligner_path() : model, input});
}

std::string phone_line(const phonetics::PhoneInterval& phone) {
  // Frame times are multiples of 10 ms; the last end is the audio's duration, which at 16 kHz
  // needs six decimals to be exact. Trailing zeros go, two decimals stay.
  const auto seconds = [](double t) {
    std::string text = fmt::format("{:.6f}", t);
    while (text.size() > 4 && text.back() == '0' && text[text.size() - 3] != '.') text.pop_back();
    return text;
  };
  return fmt::format("{} {} {}", seconds(phone.start), seconds(phone.end), phonetics::phone_name(phone.phone));
}

PcmRecognizer::PcmRecognizer(const AcousticModel& model, const audio::MfccOptions& features,
                             const StreamingRecognizerOptions& options, int input_rate)
    : recognizer_(model, features, options) {
  if (input_rate != recognizer_.sample_rate())
    resampler_ = std::make_unique<media::StreamResampler>(input_rate, recognizer_.sample_rate());
}

PcmRecognizer::~PcmRecognizer() = default;

void PcmRecognizer::push(std::span<const float> samples, std::vector<LivePhone>& phones) {
  if (resampler_) {
    resampler_->convert(samples, resampled_);
    samples = resampled_;
  }
  recognizer_.push(samples, phones);
}

void PcmRecognizer::push(std::span<const std::int16_t> samples, std::vector<LivePhone>& phones) {
  converted_.assign(samples.begin(), samples.end());
  push(std::span<const float>(converted_), phones);
}

void PcmRecognizer::finish(std::vector<LivePhone>& phones) {
  if (resampler_) {
    resampler_->flush(resampled_);
    recognizer_.push(resampled_, phones);
  }
  recognizer_.finish(phones);
}

namespace {

// Writes each new phone's line, flushed, and keeps it for the summary; warns the first time the
// score check refuses what the path says.
class PhoneWriter {
 public:
  PhoneWriter(std::ostream& out, const StreamingRecognizer& recognizer) : out_(out), recognizer_(recognizer) {}
  std::vector<LivePhone>& batch() { return batch_; }
  void write(ListenSummary& summary) {
    for (const LivePhone& p : batch_) {
      if (p.refused && summary.refused_phones++ == 0)
        warn(
            "from {:.2f} s the audio scores {:.1f} per frame (the decided path over up to its last {} frames with "
            "sound), "
            "below the {:.1f} that the aligner's training utterances allow for that many frames: not this speaker's "
            "speech? Writing SIL until it scores above",
            p.phone.start, recognizer_.window_score(), recognizer_.window_frames(), recognizer_.window_threshold());
      out_ << phone_line(p.phone) << '\n';
      summary.phones.push_back(p);
    }
    if (!batch_.empty()) out_.flush();
    if (!out_) throw Error("standard output: write failed");
    batch_.clear();
  }

 private:
  std::ostream& out_;
  const StreamingRecognizer& recognizer_;
  std::vector<LivePhone> batch_;
};

// Raw signed 16-bit little-endian mono PCM from a file descriptor, in whatever chunks arrive
// (a pipe returns as soon as some bytes are there, so a live source is not waited on).
class PcmReader {
 public:
  explicit PcmReader(int fd) : fd_(fd) {}
  // The next samples, in 16-bit units; empty at the end of the input.
  std::span<const float> read() {
    for (;;) {
      const ssize_t got = ::read(fd_, bytes_.data() + carry_, bytes_.size() - carry_);
      if (got < 0 && errno == EINTR) continue;
      if (got < 0) throw Error(std::string("standard input: read failed: ") + std::strerror(errno));
      if (got == 0) {
        if (carry_ != 0) throw Error("standard input ended inside a 16-bit sample (an odd number of bytes)");
        return {};
      }
      const std::size_t total = carry_ + static_cast<std::size_t>(got);
      const std::size_t count = total / 2;
      for (std::size_t i = 0; i < count; ++i) {
        const auto value = static_cast<std::int16_t>(static_cast<std::uint16_t>(bytes_[2 * i]) |
                                                     static_cast<std::uint16_t>(bytes_[2 * i + 1]) << 8);
        samples_[i] = static_cast<float>(value);
      }
      carry_ = total % 2;
      if (carry_ != 0) bytes_[0] = bytes_[total - 1];
      if (count > 0) return {samples_.data(), count};
    }
  }

 private:
  int fd_;
  std::array<unsigned char, 8192> bytes_{};
  std::array<float, 4096> samples_{};
  std::size_t carry_ = 0;
};

double cpu_seconds() { return static_cast<double>(std::clock()) / CLOCKS_PER_SEC; }

void write_report(const ListenTask& task, const StreamingRecognizer& recognizer, const ListenSummary& summary) {
  nlohmann::json phones = nlohmann::json::array();
  for (const LivePhone& p : summary.phones)
    phones.push_back({{"start", p.phone.start},
                      {"end", p.phone.end},
                      {"phone", std::string(phonetics::phone_name(p.phone.phone))},
                      {"decided_at", p.decided_at},
                      {"at_end", p.at_end},
                      {"refused", p.refused}});
  nlohmann::json score_check = nullptr;  // off
  if (recognizer.score_check_enabled()) {
    score_check = {{"threshold", recognizer.score_threshold()},
                   {"window_frames", recognizer.window_frames()},
                   {"refused_phones", summary.refused_phones}};
    // How close the window came to its threshold (below 0: refused), when it was ever judged.
    score_check["lowest_margin"] = std::isfinite(recognizer.lowest_margin())
                                       ? nlohmann::json(recognizer.lowest_margin())
                                       : nlohmann::json(nullptr);
  }
  const nlohmann::json report = {{"frames", summary.frames},
                                 {"digital_silence_frames", summary.digital_silence_frames},
                                 {"audio_seconds", summary.audio_seconds},
                                 {"cpu_seconds", summary.cpu_seconds},
                                 {"max_lag_frames", task.recognizer.max_lag_frames},
                                 {"forced_decisions", summary.forced_decisions},
                                 {"score_check", score_check},
                                 {"phones", phones}};
  write_text_atomically(task.report, report.dump(1) + "\n");
}

}  // namespace

ListenSummary run_listen(const ListenTask& task, int input_fd, std::ostream& out) {
  task.validate();
  const double cpu_start = cpu_seconds();
  const LoadedModel loaded = load_model(task.model.empty() ? default_aligner_path() : task.model);
  const int rate = task.input.empty() ? task.rate.value_or(16000) : media::audio_sample_rate(task.input);
  PcmRecognizer live(loaded.model, loaded.features, task.recognizer, rate);
  const StreamingRecognizer& recognizer = live.recognizer();
  ListenSummary summary;
  PhoneWriter writer(out, recognizer);
  const auto feed = [&](std::span<const float> samples) {
    live.push(samples, writer.batch());
    writer.write(summary);
  };
  if (!task.input.empty()) {
    // The file at its own rate, through the very path of standard input's samples, 10 ms at a
    // time as a live source would bring them.
    const media::AudioClip clip = media::decode_audio(task.input, rate);
    const auto chunk = static_cast<std::size_t>(std::max(1, rate / 100));
    for (std::size_t first = 0; first < clip.samples.size(); first += chunk)
      feed({clip.samples.data() + first, std::min(chunk, clip.samples.size() - first)});
  } else {
    PcmReader reader(input_fd);
    for (std::span<const float> samples = reader.read(); !samples.empty(); samples = reader.read()) feed(samples);
  }
  live.finish(writer.batch());
  writer.write(summary);

  summary.frames = recognizer.frames();
  summary.forced_decisions = recognizer.forced_decisions();
  summary.digital_silence_frames = recognizer.digital_silence_frames();
  summary.audio_seconds = recognizer.audio_seconds();
  summary.cpu_seconds = cpu_seconds() - cpu_start;
  info(
      "{:.2f} s of audio, {} frames ({} digital silence), {} phones ({} refused by the score check), {} forced "
      "decisions; {:.3f} s CPU ({:.0f}x real time)",
      summary.audio_seconds, summary.frames, summary.digital_silence_frames, summary.phones.size(),
      summary.refused_phones, summary.forced_decisions, summary.cpu_seconds,
      summary.audio_seconds / std::max(summary.cpu_seconds, 1e-9));
  if (!task.report.empty()) write_report(task, recognizer, summary);
  return summary;
}

}  // namespace lipmotion::align
