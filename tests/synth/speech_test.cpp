#include "synth/speech.hpp"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <functional>
#include <limits>
#include <set>
#include <thread>
#include <utility>

#include <fmt/format.h>
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "core/error.hpp"
#include "core/text.hpp"
#include "phonetics/lexicon.hpp"
#include "support/test_support.hpp"

namespace lipmotion::synth {
namespace {

using ::testing::HasSubstr;

const phonetics::Lexicon& cmudict() {
  static const phonetics::Lexicon lexicon = phonetics::Lexicon::load();
  return lexicon;
}

// Phones cover [0, duration) in order without gaps; words hold phones of the phone list.
void expect_consistent(const Speech& speech) {
  const phonetics::Alignment& a = speech.alignment;
  ASSERT_FALSE(a.phones.empty());
  EXPECT_DOUBLE_EQ(a.duration, static_cast<double>(speech.samples.size()) / speech.sample_rate);
  EXPECT_EQ(a.phones.front().start, 0.0);
  EXPECT_EQ(a.phones.back().end, a.duration);
  for (std::size_t i = 0; i < a.phones.size(); ++i) {
    EXPECT_LT(a.phones[i].start, a.phones[i].end) << i;
    if (i > 0) {
      EXPECT_EQ(a.phones[i].start, a.phones[i - 1].end) << i;
    }
  }
  double last_end = 0.0;
  for (const phonetics::WordInterval& w : a.words) {
    ASSERT_FALSE(w.phones.empty()) << w.word;
    EXPECT_GE(w.start, last_end) << w.word;
    EXPECT_EQ(w.start, w.phones.front().start);
    EXPECT_EQ(w.end, w.phones.back().end);
    for (const phonetics::PhoneInterval& p : w.phones) EXPECT_NE(p.phone, phonetics::kSilence) << w.word;
    last_end = w.end;
  }
}

std::vector<std::string> word_names(const phonetics::Alignment& a) {
  std::vector<std::string> names;
  for (const auto& w : a.words) names.push_back(w.word);
  return names;
}

TEST(Speech, SpeaksGridSentenceWithConsistentAlignment) {
  const Speech speech = synthesize("Bin blue at F two now.", {});
  EXPECT_EQ(speech.sample_rate, 22050);
  expect_consistent(speech);
  EXPECT_THAT(word_names(speech.alignment), ::testing::ElementsAre("bin", "blue", "at", "f", "two", "now"));
  EXPECT_EQ(phonetics::format_pronunciation([&] {
              phonetics::Pronunciation p;
              for (const auto& ph : speech.alignment.words[0].phones) p.push_back(ph.phone);
              return p;
            }()),
            "B IH N");
  EXPECT_EQ(speech.alignment.phones.front().phone, phonetics::kSilence);
  EXPECT_EQ(speech.alignment.phones.back().phone, phonetics::kSilence);
  // Speech, not silence: the samples carry energy.
  double energy = 0.0;
  for (const auto s : speech.samples) energy += static_cast<double>(s) * s;
  EXPECT_GT(energy / static_cast<double>(speech.samples.size()), 1e4);
}

// eSpeak's event for a voiceless stop comes at its release; the closure's silence before it is
// the stop's, in every language, so no sound before a stop ends in silence.
TEST(Speech, AVoicelessStopHoldsTheSilenceOfItsClosure) {
  for (const auto& [voice, text] : {std::pair{"en-us", "a papa top, a catch"}, std::pair{"it", "otto papa accia"},
                                    std::pair{"fr", "le petit café"}}) {
    SpeechOptions options;
    options.voice = voice;
    const Speech speech = synthesize(text, options);
    int stops = 0;
    for (std::size_t i = 1; i < speech.alignment.phones.size(); ++i) {
      const phonetics::PhoneInterval& phone = speech.alignment.phones[i];
      const phonetics::PhoneInterval& before = speech.alignment.phones[i - 1];
      const std::string name(phonetics::phone_name(phone.phone));
      if ((name != "P" && name != "T" && name != "K" && name != "CH") || before.phone == phonetics::kSilence) continue;
      ++stops;
      // The last 5 ms of the sound before: not all silent.
      const auto end = static_cast<std::size_t>(std::lround(before.end * speech.sample_rate));
      const auto begin = end - static_cast<std::size_t>(speech.sample_rate / 200);
      const bool silent = std::all_of(speech.samples.begin() + static_cast<std::ptrdiff_t>(begin),
                                      speech.samples.begin() + static_cast<std::ptrdiff_t>(end),
                                      [](std::int16_t s) { return std::abs(int{s}) <= 8; });
      EXPECT_FALSE(silent) << voice << ": " << phonetics::phone_name(before.phone) << " before " << name << " at "
                           << phone.start;
    }
    EXPECT_GE(stops, 3) << voice;
  }
}

TEST(Speech, RateChangesTheDuration) {
  SpeechOptions slow, fast;
  slow.rate = 100;
  fast.rate = 300;
  const double slow_s = synthesize("place green with nine again", slow).alignment.duration;
  const double fast_s = synthesize("place green with nine again", fast).alignment.duration;
  EXPECT_GT(slow_s, 2.0 * fast_s);
}

TEST(Speech, StreamsPhonesInTimeOrderAsTheyBecomeFinal) {
  struct Recorder final : SpeechSink {
    int rate = 0;
    std::size_t samples = 0;
    std::vector<phonetics::PhoneInterval> received;
    bool phone_ahead_of_audio = false;
    void start(int r) override { rate = r; }
    void audio(std::span<const std::int16_t> s) override { samples += s.size(); }
    void phones(std::span<const phonetics::PhoneInterval> p) override {
      for (const auto& x : p) {
        // A phone is handed on only once the audio it covers has been.
        if (x.end * rate > static_cast<double>(samples) + 1e-6) phone_ahead_of_audio = true;
        received.push_back(x);
      }
    }
  } recorder;
  const phonetics::Alignment a = speak("Set white by a four please.", {}, recorder);
  EXPECT_EQ(recorder.rate, 22050);
  EXPECT_FALSE(recorder.phone_ahead_of_audio);
  ASSERT_EQ(recorder.received.size(), a.phones.size());
  for (std::size_t i = 0; i < a.phones.size(); ++i) {
    EXPECT_EQ(recorder.received[i].phone, a.phones[i].phone);
    EXPECT_EQ(recorder.received[i].start, a.phones[i].start);
    EXPECT_EQ(recorder.received[i].end, a.phones[i].end);
  }
}

std::vector<phonetics::PhoneId> phone_sequence(const phonetics::Alignment& a) {
  std::vector<phonetics::PhoneId> ids;
  for (const auto& p : a.phones) ids.push_back(p.phone);
  return ids;
}

TEST(Speech, ThreadsTakeTurnsAndGetTheSameSpeech) {
  const Speech alone = synthesize("lay red at g nine soon", {});
  std::vector<Speech> results(4);
  std::vector<std::thread> threads;
  for (auto& r : results) threads.emplace_back([&r] { r = synthesize("lay red at g nine soon", {}); });
  for (auto& t : threads) t.join();
  for (const Speech& r : results) {
    expect_consistent(r);
    // eSpeak's waveform differs by a few samples from call to call (its generator keeps state),
    // so the same speech means the same phones and the same length within a millisecond.
    EXPECT_NEAR(r.alignment.duration, alone.alignment.duration, 1e-3);
    EXPECT_EQ(phone_sequence(r.alignment), phone_sequence(alone.alignment));
    EXPECT_EQ(word_names(r.alignment), word_names(alone.alignment));
  }
}

TEST(Speech, BadInputsAreClearErrors) {
  EXPECT_THROW(synthesize("   \n", {}), UsageError);
  SpeechOptions options;
  options.rate = 5000;
  EXPECT_THROW(synthesize("hello", options), UsageError);
  options.rate = 79;
  EXPECT_THROW(synthesize("hello", options), UsageError);
  options = {};
  options.voice = "en-xx-nonexistent";
  try {
    synthesize("hello", options);
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_THAT(e.what(), HasSubstr("en-xx-nonexistent"));
  }
  // Punctuation alone: eSpeak says nothing.
  EXPECT_THROW(synthesize("...", {}), Error);
}

// Word lists and the share of words whose eSpeak phones are one of CMUdict's pronunciations.
struct Agreement {
  std::size_t words = 0, matching = 0;
  std::size_t phones = 0, phone_edits = 0;  // CMUdict's phones, and edits to the nearest variant
  std::vector<std::string> differing;       // "word: espeak phones"
  double phone_error() const {
    return phones == 0 ? 0.0 : static_cast<double>(phone_edits) / static_cast<double>(phones);
  }
  double share() const { return words == 0 ? 0.0 : static_cast<double>(matching) / static_cast<double>(words); }
};

// The phones eSpeak speaks for a word (its phoneme events).
phonetics::Pronunciation spoken_phones(const std::string& word) {
  const Speech speech = synthesize(word, {});
  phonetics::Pronunciation spoken;
  for (const auto& w : speech.alignment.words)
    for (const auto& p : w.phones) spoken.push_back(p.phone);
  return spoken;
}

Agreement agreement_with_cmudict(
    const std::vector<std::string>& words,
    const std::function<phonetics::Pronunciation(const std::string&)>& pronounce = spoken_phones) {
  Agreement result;
  for (const std::string& word : words) {
    const auto* variants = cmudict().find(word);
    if (variants == nullptr) continue;
    const phonetics::Pronunciation spoken = pronounce(word);
    ++result.words;
    std::size_t best = std::numeric_limits<std::size_t>::max(), best_length = 0;
    for (const phonetics::Pronunciation& variant : *variants) {
      if (const std::size_t d = phonetics::phone_edit_distance(spoken, variant); d < best) {
        best = d;
        best_length = variant.size();
      }
    }
    result.phone_edits += best;
    result.phones += best_length;
    if (std::find(variants->begin(), variants->end(), spoken) != variants->end()) {
      ++result.matching;
    } else {
      result.differing.push_back(word + ": " + phonetics::format_pronunciation(spoken) + " (CMUdict " +
                                 phonetics::format_pronunciation(variants->front()) + ")");
    }
  }
  return result;
}

std::vector<std::string> common_words() {
  std::vector<std::string> words;
  std::set<std::string> seen;
  const std::string list = read_file(testing::source_dir() / "tests/synth/common_words.txt");
  for (const auto line : split(list, '\n')) {
    if (trim(line).starts_with("#")) continue;
    for (const auto word : split_whitespace(line))
      if (seen.insert(std::string(word)).second) words.emplace_back(word);
  }
  return words;
}

TEST(Speech, EveryEnglishVoiceSpeaksOnlyPhonemesTheTableKnows) {
  // Every third common word: the voices' phonemes in a couple of seconds.
  std::string text;
  const auto words = common_words();
  for (std::size_t i = 0; i < words.size(); i += 3) text += words[i] + " ";
  for (const char* voice :
       {"en-us", "en-gb", "en-gb-scotland", "en-gb-x-rp", "en-029", "en-us-nyc", "en-gb-x-gbclan", "en-gb-x-gbcwmd"}) {
    SpeechOptions options;
    options.voice = voice;
    options.rate = kMaximumRate;
    EXPECT_NO_THROW(expect_consistent(synthesize(text, options))) << voice;
  }
}

TEST(Speech, CommonWordsAgreeWithCmudict) {
  const std::vector<std::string> words = common_words();
  const Agreement a = agreement_with_cmudict(words);
  ASSERT_GE(a.words, 450u);
  std::string examples;
  for (std::size_t i = 0; i < a.differing.size() && i < 15; ++i) examples += "\n  " + a.differing[i];
  std::printf("eSpeak en-us vs CMUdict, common words: %zu of %zu (%.1f%%) match a variant, %.1f%% phone edits%s\n",
              a.matching, a.words, 100.0 * a.share(), 100.0 * a.phone_error(), examples.c_str());
  EXPECT_GE(a.share(), 0.90);
  EXPECT_LE(a.phone_error(), 0.02);
}

// Every 100th base word of CMUdict: names, rare and foreign words included.
std::vector<std::string> cmudict_sample() {
  std::vector<std::string> words;
  std::ifstream dict(phonetics::default_cmudict_path());
  std::string line;
  for (std::size_t n = 0; std::getline(dict, line);) {
    const auto fields = split_whitespace(line);
    if (fields.empty() || fields[0].find('(') != std::string_view::npos) continue;
    if (n++ % 100 == 0) words.emplace_back(fields[0]);
  }
  return words;
}

TEST(Speech, EveryPhonemeOfASampleOfCmudictMapsAndMostWordsAgree) {
  // Speaking them fails if eSpeak emits a phoneme the table lacks.
  const Agreement a = agreement_with_cmudict(cmudict_sample());
  ASSERT_GE(a.words, 1200u);
  std::printf("eSpeak en-us vs CMUdict, every 100th word: %zu of %zu (%.1f%%) match a variant, %.1f%% phone edits\n",
              a.matching, a.words, 100.0 * a.share(), 100.0 * a.phone_error());
  EXPECT_GE(a.share(), 0.5);
  EXPECT_LE(a.phone_error(), 0.15);
}

TEST(GuessPronunciation, AgreesWithCmudictAsTheSpokenPhonesDo) {
  // A guess is what eSpeak would speak: the same agreement with CMUdict on the sample.
  const auto guess = [](const std::string& word) { return guess_pronunciation(word); };
  const Agreement a = agreement_with_cmudict(cmudict_sample(), guess);
  std::printf(
      "eSpeak en-us guesses vs CMUdict, every 100th word: %zu of %zu (%.1f%%) match a variant, %.1f%% phone edits\n",
      a.matching, a.words, 100.0 * a.share(), 100.0 * a.phone_error());
  EXPECT_GE(a.share(), 0.5);
  EXPECT_LE(a.phone_error(), 0.15);
  const Agreement common = agreement_with_cmudict(common_words(), guess);
  EXPECT_GE(common.share(), 0.90);
  for (const char* word : {"blue", "seven", "again", "please"})
    EXPECT_EQ(guess_pronunciation(word), cmudict().find(word)->front()) << word;
  EXPECT_EQ(phonetics::format_pronunciation(guess_pronunciation("soonish")), "S UW N IH SH");
}

TEST(GuessPronunciation, BadInputsAreClearErrors) {
  EXPECT_THROW(guess_pronunciation("  "), UsageError);
  EXPECT_THROW(guess_pronunciation("..."), Error);
  EXPECT_THROW(guess_pronunciation("hello", "en-xx-nonexistent"), Error);
}

}  // namespace
}  // namespace lipmotion::synth
