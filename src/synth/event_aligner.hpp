// eSpeak NG's events turned into an Alignment (docs/FORMATS.md, "Alignments") as they arrive: word events name
// the words, phoneme events start phones, and a phone is final when the next one starts. The
// streaming path hands each final interval on at once; the whole alignment is there at the end.
// eSpeak's event for a voiceless stop or affricate comes at its release, after the silence of
// its closure: that silence is the stop's (the lips or tongue are closed), as an aligner of
// recorded speech would have it, not the sound's before.
#pragma once

#include <cstddef>
#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "phonetics/alignment.hpp"
#include "synth/espeak_phones.hpp"

namespace lipmotion::synth {

class EventAligner {
 public:
  // `text` is what eSpeak was given (word events point into it); `sample_rate` its output rate;
  // `language` the voice's (voice_language): its phonemes become phones by its table until
  // eSpeak switches language ("(en)"), then by the new one's; by articulation, as the nearest
  // of `available`, each as `face` has it (espeak_phones).
  EventAligner(std::string_view text, int sample_rate, std::string_view language = "en",
               const std::array<bool, phonetics::kPhoneCount>& available = phonetics::all_phones(),
               const phonetics::PhoneArticulations& face = phonetics::phone_articulations());

  // eSpeak's word event: 1-based position and length in characters (code points) of `text`.
  // Events inside the same blank-separated token ("1999" spoken as three words, "e-mail") make
  // one word, named by the token in lower case without its surrounding punctuation.
  void word(std::size_t position, std::size_t length);
  // eSpeak's output as it comes, before the events of the same samples: where it is silent.
  void audio(std::span<const std::int16_t> samples);
  // A phoneme event starting at output sample `sample`. Returns the intervals that became final
  // (valid until the next call). A mnemonic whose phones are a fallback (espeak_phones) is noted.
  std::span<const phonetics::PhoneInterval> phoneme(std::string_view mnemonic, std::int64_t sample);
  // One line per mnemonic that fell back, naming the first word it came in and its phones.
  const std::vector<std::string>& fallbacks() const { return fallbacks_; }
  // The latest sample an event named: at high rates (eSpeak speeds speech up after making it)
  // events can point a few milliseconds past the last sample, and the audio must then be padded.
  std::int64_t last_event_sample() const { return pending_.start; }
  // The end of the audio (at least last_event_sample()): the last phone ends here. Returns the
  // last final intervals.
  std::span<const phonetics::PhoneInterval> finish(std::int64_t total_samples);

  // After finish(): words with phones, phones covering [0, duration) without gaps.
  phonetics::Alignment take_alignment();

 private:
  struct Token {
    std::size_t begin = 0, end = 0;  // code point positions [begin, end) in the text
    std::string word;
  };
  // eSpeak's unit of time: one phoneme event's phones, from its sample to the next event's.
  struct Unit {
    std::vector<phonetics::PhoneId> phones{phonetics::kSilence};
    std::int64_t start = 0, end = 0;
    std::ptrdiff_t word = -1;  // index into alignment_.words, -1 for silence
  };
  double seconds(std::int64_t sample) const { return static_cast<double>(sample) / sample_rate_; }
  void close_pending(std::int64_t end);
  void emit_held();
  void note_fallback(std::string_view mnemonic, std::span<const phonetics::PhoneId> phones);
  // The start of the silence that ends where a closure's event at `sample` releases it, if any.
  std::optional<std::int64_t> closure_start(std::int64_t sample);

  std::vector<Token> tokens_;
  int sample_rate_;
  std::string language_;
  std::array<bool, phonetics::kPhoneCount> available_;
  phonetics::PhoneArticulations face_;
  std::vector<std::string> fallen_back_;  // mnemonics already noted
  std::vector<std::string> fallbacks_;
  std::ptrdiff_t current_token_ = -1;
  std::ptrdiff_t current_word_ = -1;
  // Silences in the audio since the pending unit's start, [start, end) in samples, and the one
  // the audio ends in (start, or -1).
  std::vector<std::pair<std::int64_t, std::int64_t>> silences_;
  std::int64_t samples_ = 0, silent_since_ = -1;
  std::int64_t min_closure_samples_;  // the shortest silence that is a closure
  Unit pending_;                      // started, end unknown
  Unit held_;                         // ended, handed on once the next unit shows it needs no share of its time
  bool has_held_ = false;
  std::vector<phonetics::PhoneInterval> closed_;
  phonetics::Alignment alignment_;
  bool finished_ = false;
};

}  // namespace lipmotion::synth
