// Text to speech with eSpeak NG: 16-bit mono samples at eSpeak's rate (22050 Hz) and the
// alignment its own phoneme events give (CONTRACT §4), handed on while it speaks, so that face
// frames can follow the phones as they come.
#pragma once

#include <cstdint>
#include <filesystem>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "core/limits.hpp"
#include "phonetics/alignment.hpp"
#include "phonetics/lexicon.hpp"

namespace lipmotion::synth {

inline constexpr int kMinimumRate = 80;   // words per minute: eSpeak's own limits
inline constexpr int kMaximumRate = 450;
inline constexpr int kDefaultRate = 175;

struct SpeechOptions {
  // An eSpeak NG English voice ("en-us", "en-gb", "en-us+f3" …): the phone table is English.
  std::string voice = "en-us";
  int rate = kDefaultRate;  // words per minute
  // The longest speech made (--max-duration): a long text stops with an Error once its speech
  // passes this, before its samples take unbounded memory.
  double max_duration = kDefaultMaxDurationSeconds;
  // UsageError for a rate outside [80, 450], a non-English voice or a max_duration that is not
  // a positive number.
  void validate() const;
};

// What a synthesis hands on as it goes, in time order.
class SpeechSink {
 public:
  virtual ~SpeechSink() = default;
  virtual void start(int sample_rate) = 0;
  virtual void audio(std::span<const std::int16_t> samples) = 0;
  // Phone intervals that have become final (each ends where the next starts; SIL included).
  virtual void phones(std::span<const PhoneInterval> intervals) = 0;
};

// Speaks `text`, calling the sink as eSpeak produces audio and phones, and returns the whole
// alignment (its `audio` left empty). One synthesis at a time across threads: eSpeak NG is a
// process-wide singleton. UsageError for blank text; Error when eSpeak's data is missing, the
// voice is unknown, eSpeak speaks no word, or the speech lasts longer than max_duration (naming
// `source`, where the text came from).
Alignment speak(std::string_view text, const SpeechOptions& options, SpeechSink& sink,
                const std::filesystem::path& source = "the text");

struct Speech {
  int sample_rate = 0;
  std::vector<std::int16_t> samples;
  Alignment alignment;
};

// speak() into memory.
Speech synthesize(std::string_view text, const SpeechOptions& options, const std::filesystem::path& source = "the text");

// The phones eSpeak NG's dictionary and letter-to-sound rules give one word, in the 41-phone set
// (the voice's accent: en-us by default): a guess for a word the lexicon lacks. Error when eSpeak
// gives no phones for it.
Pronunciation guess_pronunciation(std::string_view word, const std::string& voice = "en-us");

}  // namespace lipmotion::synth
