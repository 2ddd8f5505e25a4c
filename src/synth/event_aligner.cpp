#include "synth/event_aligner.hpp"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdlib>

#include "core/error.hpp"
#include "core/text.hpp"
#include "synth/espeak_mnemonic.hpp"
#include "synth/espeak_phones.hpp"

namespace lipmotion::synth {
namespace {

bool is_blank(char c) { return c == ' ' || c == '\t' || c == '\n' || c == '\r' || c == '\f' || c == '\v'; }

bool is_ascii_punctuation(char c) {
  return static_cast<unsigned char>(c) < 0x80 && std::ispunct(static_cast<unsigned char>(c));
}

// Digital silence, as eSpeak writes a closure: this quiet for at least this long.
constexpr int kSilentAmplitude = 8;
constexpr double kMinimumClosureSeconds = 0.005;
// A closure's silence ends at its release's event, give or take this.
constexpr double kReleaseToleranceSeconds = 0.001;

// A mnemonic that starts with a stop or an affricate of the mouth, nasals aside (by the
// notation: "p", "t#", "tS", "?").
bool is_oral_closure(std::string_view mnemonic) {
  const MnemonicSounds sounds = mnemonic_sounds(mnemonic);
  if (sounds.sounds.empty()) return false;
  const phonetics::Articulation& a = sounds.sounds.front();
  return a.stricture <= 0.2 && !a.nasal && !a.silent;
}

std::string word_name(std::string_view token) {
  while (!token.empty() && is_ascii_punctuation(token.front())) token.remove_prefix(1);
  while (!token.empty() && is_ascii_punctuation(token.back())) token.remove_suffix(1);
  return to_lower(token);
}

}  // namespace

EventAligner::EventAligner(std::string_view text, int sample_rate, std::string_view language,
                           const std::array<bool, phonetics::kPhoneCount>& available,
                           const phonetics::PhoneArticulations& face)
    : sample_rate_(sample_rate),
      language_(language),
      available_(available),
      face_(face),
      min_closure_samples_(static_cast<std::int64_t>(std::ceil(kMinimumClosureSeconds * sample_rate))) {
  // Blank-separated tokens, with their positions counted in code points as eSpeak counts them.
  std::size_t position = 0;
  std::size_t byte = 0;
  while (byte < text.size()) {
    if (is_blank(text[byte])) {
      ++byte;
      ++position;
      continue;
    }
    Token token;
    token.begin = position;
    const std::size_t first_byte = byte;
    while (byte < text.size() && !is_blank(text[byte])) {
      // A code point starts at every byte that is not a UTF-8 continuation byte (10xxxxxx).
      if ((static_cast<unsigned char>(text[byte]) & 0xC0) != 0x80) ++position;
      ++byte;
    }
    token.end = position;
    token.word = word_name(text.substr(first_byte, byte - first_byte));
    tokens_.push_back(std::move(token));
  }
}

void EventAligner::word(std::size_t position, std::size_t length) {
  const std::size_t first = position > 0 ? position - 1 : 0;
  const std::size_t last = first + std::max<std::size_t>(length, 1);
  const auto token =
      std::find_if(tokens_.begin(), tokens_.end(), [&](const Token& t) { return t.begin < last && first < t.end; });
  if (token == tokens_.end()) return;  // a word eSpeak made up outside the text: keep the last
  const auto index = token - tokens_.begin();
  if (index == current_token_) return;
  current_token_ = index;
  current_word_ = static_cast<std::ptrdiff_t>(alignment_.words.size());
  alignment_.words.push_back({token->word, 0.0, 0.0, {}});
}

void EventAligner::audio(std::span<const std::int16_t> samples) {
  for (const std::int16_t value : samples) {
    if (std::abs(int{value}) <= kSilentAmplitude) {
      if (silent_since_ < 0) silent_since_ = samples_;
    } else if (silent_since_ >= 0) {
      if (samples_ - silent_since_ >= min_closure_samples_) silences_.emplace_back(silent_since_, samples_);
      silent_since_ = -1;
    }
    ++samples_;
  }
}

std::optional<std::int64_t> EventAligner::closure_start(std::int64_t sample) {
  std::erase_if(silences_, [&](const auto& silence) { return silence.second < pending_.start; });
  const auto tolerance = static_cast<std::int64_t>(kReleaseToleranceSeconds * sample_rate_);
  const auto releases_here = [&](std::int64_t start, std::int64_t end) {
    return end - start >= min_closure_samples_ && std::abs(end - sample) <= tolerance;
  };
  if (silent_since_ >= 0 && releases_here(silent_since_, samples_)) return silent_since_;
  for (const auto& [start, end] : silences_)
    if (releases_here(start, end)) return start;
  return std::nullopt;
}

std::span<const phonetics::PhoneInterval> EventAligner::phoneme(std::string_view mnemonic, std::int64_t sample) {
  closed_.clear();
  if (mnemonic.starts_with('(') && mnemonic.ends_with(')')) language_ = mnemonic.substr(1, mnemonic.size() - 2);
  const auto [phones, fallback] = espeak_phones(mnemonic, language_, available_, face_);
  if (fallback) note_fallback(mnemonic, phones);
  if (phones.empty()) return {};  // a modifier: its time stays with the phone before
  // eSpeak's events come in time order; a stray earlier one must not make an interval reversed.
  sample = std::max(sample, pending_.start);
  const bool silence = phones.front() == phonetics::kSilence;
  const bool pending_silence = pending_.word < 0;
  if (silence && pending_silence) return {};
  if (!silence && !pending_silence && pending_.word == current_word_ && phones.size() == 1 &&
      absorbed_after(pending_.phones.back(), phones.front())) {
    return {};
  }
  // A voiceless closure inside speech starts where its silence does (after a pause, the pause
  // keeps its silence).
  if (!silence && !pending_silence && is_oral_closure(mnemonic))
    if (const auto start = closure_start(sample)) sample = std::max(*start, pending_.start);
  close_pending(sample);
  pending_.phones.assign(phones.begin(), phones.end());
  pending_.start = sample;
  pending_.word = silence ? -1 : current_word_;
  if (!silence && current_word_ < 0) {
    // Speech before any word event (eSpeak always sends one first): a word of its own.
    current_word_ = pending_.word = static_cast<std::ptrdiff_t>(alignment_.words.size());
    alignment_.words.push_back({"", 0.0, 0.0, {}});
  }
  return closed_;
}

void EventAligner::note_fallback(std::string_view mnemonic, std::span<const phonetics::PhoneId> phones) {
  if (std::find(fallen_back_.begin(), fallen_back_.end(), mnemonic) != fallen_back_.end()) return;
  fallen_back_.emplace_back(mnemonic);
  // The word eSpeak is in (its word event comes before its phonemes).
  const std::string word =
      current_word_ >= 0 ? alignment_.words[static_cast<std::size_t>(current_word_)].word : "(before the first word)";
  std::string names;
  for (const phonetics::PhoneId phone : phones) {
    if (!names.empty()) names += ' ';
    names += phonetics::phone_name(phone);
  }
  fallbacks_.push_back("eSpeak NG phoneme '" + std::string(mnemonic) + "' in '" + word + "' is not in the " +
                       (is_english(language_) ? "English table" : "notation docs/PHONES.md reads") + ": spoken as " +
                       (names.empty() ? std::string("nothing") : names) + ", the nearest by articulation");
}

void EventAligner::close_pending(std::int64_t end) {
  pending_.end = end;
  if (end <= pending_.start) {
    // A phone of no duration: a word's phone shares the time of the word's phone before it
    // (the "l" of "all" is voiced in the vowel's glide); anything else covers no time.
    if (pending_.word >= 0 && has_held_ && held_.word == pending_.word)
      held_.phones.insert(held_.phones.end(), pending_.phones.begin(), pending_.phones.end());
    return;
  }
  emit_held();
  held_ = pending_;
  has_held_ = true;
}

void EventAligner::emit_held() {
  if (!has_held_) return;
  has_held_ = false;
  const double t0 = seconds(held_.start);
  const double t1 = seconds(held_.end);
  const auto parts = static_cast<double>(held_.phones.size());
  for (std::size_t i = 0; i < held_.phones.size(); ++i) {
    // eSpeak gives one time for its two-phone units: the phones share it equally.
    const double start = t0 + (t1 - t0) * static_cast<double>(i) / parts;
    const double end = i + 1 == held_.phones.size() ? t1 : t0 + (t1 - t0) * static_cast<double>(i + 1) / parts;
    const phonetics::PhoneInterval interval{held_.phones[i], start, end};
    alignment_.phones.push_back(interval);
    closed_.push_back(interval);
    if (held_.word >= 0) {
      auto& word = alignment_.words[static_cast<std::size_t>(held_.word)];
      if (word.phones.empty()) word.start = interval.start;
      word.end = interval.end;
      word.phones.push_back(interval);
    }
  }
}

std::span<const phonetics::PhoneInterval> EventAligner::finish(std::int64_t total_samples) {
  closed_.clear();
  if (total_samples < pending_.start)
    throw Error("internal: eSpeak's audio ends before its last phoneme starts (pad it to last_event_sample())");
  close_pending(total_samples);
  emit_held();
  finished_ = true;
  alignment_.duration = seconds(total_samples);
  std::erase_if(alignment_.words, [](const phonetics::WordInterval& w) { return w.phones.empty(); });
  return closed_;
}

phonetics::Alignment EventAligner::take_alignment() {
  if (!finished_) throw Error("internal: the alignment of eSpeak's events was taken before the end of the speech");
  return std::move(alignment_);
}

}  // namespace lipmotion::synth
