// Text to speech with eSpeak NG: 16-bit mono samples at eSpeak's rate (22050 Hz) and the
// alignment its own phoneme events give (docs/FORMATS.md, "Alignments"), handed on while it speaks, so that face
// frames can follow the phones as they come.
#pragma once

#include <array>
#include <cstdint>
#include <filesystem>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "core/limits.hpp"
#include "phonetics/alignment.hpp"
#include "phonetics/articulation.hpp"
#include "phonetics/lexicon.hpp"

namespace lipmotion::synth {

inline constexpr int kMinimumRate = 80;  // words per minute: eSpeak's own limits
inline constexpr int kMaximumRate = 450;
inline constexpr int kDefaultRate = 175;

struct SpeechOptions {
  // An eSpeak NG voice ("en-us", "en-gb", "en-us+f3", "fr", "de" …). Another language's
  // phonemes become the nearest English phones by articulation (espeak_phones.hpp), with a warning.
  std::string voice = "en-us";
  int rate = kDefaultRate;  // words per minute
  // The phones the face was fitted on: another language's phonemes become the nearest of these.
  std::array<bool, phonetics::kPhoneCount> face_phones = phonetics::all_phones();
  // How the face makes each phone, as that choice sees it: the articulatory table, or the
  // speaker's own measured mouth shapes (face_phones.hpp).
  phonetics::PhoneArticulations face_articulations = phonetics::phone_articulations();
  // The longest speech made (--max-duration): a long text stops with an Error once its speech
  // passes this, before its samples take unbounded memory.
  double max_duration = kDefaultMaxDurationSeconds;
  // UsageError for a rate outside [80, 450] or a max_duration that is not a positive number.
  void validate() const;
};

// What a synthesis hands on as it goes, in time order.
class SpeechSink {
 public:
  virtual ~SpeechSink() = default;
  virtual void start(int sample_rate) = 0;
  virtual void audio(std::span<const std::int16_t> samples) = 0;
  // Phone intervals that have become final (each ends where the next starts; SIL included).
  virtual void phones(std::span<const phonetics::PhoneInterval> intervals) = 0;
};

// Speaks `text`, calling the sink as eSpeak produces audio and phones, and returns the whole
// alignment (its `audio` left empty). Warns once when the voice is not English, and once for
// each phoneme that fell back to its articulation, naming its word. One synthesis at a time
// across threads: eSpeak NG is a process-wide singleton. UsageError for blank text; Error when
// eSpeak's data is missing, the voice is unknown, eSpeak speaks no word, or the speech lasts
// longer than max_duration (naming `source`, where the text came from).
phonetics::Alignment speak(std::string_view text, const SpeechOptions& options, SpeechSink& sink,
                           const std::filesystem::path& source = "the text");

struct Speech {
  int sample_rate = 0;
  std::vector<std::int16_t> samples;
  phonetics::Alignment alignment;
};

// speak() into memory.
Speech synthesize(std::string_view text, const SpeechOptions& options,
                  const std::filesystem::path& source = "the text");

// The phones eSpeak NG's dictionary and letter-to-sound rules give one word, in the 41-phone set
// (the voice's accent: en-us by default): a guess for a word the lexicon lacks. A phoneme outside
// the voice's table warns and falls back to its articulation. Error when eSpeak gives no phones for it.
phonetics::Pronunciation guess_pronunciation(std::string_view word, const std::string& voice = "en-us");

}  // namespace lipmotion::synth
