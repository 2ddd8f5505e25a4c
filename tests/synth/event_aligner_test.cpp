#include "synth/event_aligner.hpp"

#include <cmath>
#include <tuple>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "core/error.hpp"

namespace lipmotion::synth {
namespace {

// 100 samples a second: sample numbers read as hundredths of a second.
constexpr int kRate = 100;

struct Phone {
  std::string name;
  double start, end;
  // Times equal up to rounding (a shared interval is split by division).
  bool operator==(const Phone& o) const {
    return name == o.name && std::abs(start - o.start) < 1e-12 && std::abs(end - o.end) < 1e-12;
  }
};
std::ostream& operator<<(std::ostream& os, const Phone& p) {
  return os << p.name << "[" << p.start << "," << p.end << ")";
}

std::vector<Phone> listed(const std::vector<phonetics::PhoneInterval>& intervals) {
  std::vector<Phone> out;
  for (const auto& p : intervals) out.push_back({std::string(phonetics::phone_name(p.phone)), p.start, p.end});
  return out;
}

using ::testing::ElementsAre;

TEST(EventAligner, PhonesCoverTheAudioAndWordsHoldTheirPhones) {
  EventAligner aligner("Hi, you!", kRate);
  aligner.word(1, 2);
  EXPECT_TRUE(aligner.phoneme("h", 10).empty());
  const auto leading = aligner.phoneme("aI", 20);  // HH lasts: the leading silence is final
  EXPECT_THAT(listed({leading.begin(), leading.end()}), ElementsAre(Phone{"SIL", 0, 0.1}));
  const auto closed = aligner.phoneme("_:", 50);  // AY ended: HH, held until then, is final
  EXPECT_THAT(listed({closed.begin(), closed.end()}), ElementsAre(Phone{"HH", 0.1, 0.2}));
  aligner.phoneme("_", 60);  // a second pause extends the first
  aligner.word(5, 3);
  aligner.phoneme("j", 70);
  aligner.phoneme("u:", 80);
  aligner.phoneme("_:", 100);
  aligner.finish(120);
  const phonetics::Alignment a = aligner.take_alignment();
  EXPECT_DOUBLE_EQ(a.duration, 1.2);
  EXPECT_THAT(listed(a.phones),
              ElementsAre(Phone{"SIL", 0, 0.1}, Phone{"HH", 0.1, 0.2}, Phone{"AY", 0.2, 0.5}, Phone{"SIL", 0.5, 0.7},
                          Phone{"Y", 0.7, 0.8}, Phone{"UW", 0.8, 1.0}, Phone{"SIL", 1.0, 1.2}));
  ASSERT_EQ(a.words.size(), 2u);
  EXPECT_EQ(a.words[0].word, "hi");
  EXPECT_DOUBLE_EQ(a.words[0].start, 0.1);
  EXPECT_DOUBLE_EQ(a.words[0].end, 0.5);
  EXPECT_THAT(listed(a.words[0].phones), ElementsAre(Phone{"HH", 0.1, 0.2}, Phone{"AY", 0.2, 0.5}));
  EXPECT_EQ(a.words[1].word, "you");
  EXPECT_THAT(listed(a.words[1].phones), ElementsAre(Phone{"Y", 0.7, 0.8}, Phone{"UW", 0.8, 1.0}));
}

TEST(EventAligner, TwoPhoneUnitsShareTheirTimeAndModifiersJoinThePhoneBefore) {
  EventAligner aligner("fire api", kRate);
  aligner.word(1, 4);
  aligner.phoneme("f", 0);
  aligner.phoneme("aI3", 10);  // AY ER over [0.1, 0.5)
  aligner.word(6, 3);
  aligner.phoneme("p", 50);
  aligner.phoneme("i:", 60);
  aligner.phoneme(";", 70);  // the glide stays in IY
  aligner.phoneme("aI", 80);
  aligner.finish(100);
  const phonetics::Alignment a = aligner.take_alignment();
  EXPECT_THAT(listed(a.phones), ElementsAre(Phone{"F", 0, 0.1}, Phone{"AY", 0.1, 0.3}, Phone{"ER", 0.3, 0.5},
                                            Phone{"P", 0.5, 0.6}, Phone{"IY", 0.6, 0.8}, Phone{"AY", 0.8, 1.0}));
  EXPECT_EQ(a.words[0].phones.size(), 3u);
  EXPECT_EQ(a.words[1].phones.size(), 3u);
}

TEST(EventAligner, AnRAfterErInOneWordIsOnePhoneButNotAcrossWords) {
  EventAligner aligner("colouring her red", kRate);
  aligner.word(1, 9);
  aligner.phoneme("k", 0);
  aligner.phoneme("V", 10);
  aligner.phoneme("l", 20);
  aligner.phoneme("3", 30);
  aligner.phoneme("r-", 40);  // absorbed: ER lasts to the next phone
  aligner.phoneme("I", 50);
  aligner.phoneme("N", 60);
  aligner.word(11, 3);
  aligner.phoneme("h", 70);
  aligner.phoneme("3:", 80);
  aligner.word(15, 3);
  aligner.phoneme("r", 90);  // another word: kept
  aligner.phoneme("E", 100);
  aligner.phoneme("d", 110);
  aligner.finish(120);
  const phonetics::Alignment a = aligner.take_alignment();
  ASSERT_EQ(a.words.size(), 3u);
  EXPECT_THAT(listed(a.words[0].phones),
              ElementsAre(Phone{"K", 0, 0.1}, Phone{"AH", 0.1, 0.2}, Phone{"L", 0.2, 0.3}, Phone{"ER", 0.3, 0.5},
                          Phone{"IH", 0.5, 0.6}, Phone{"NG", 0.6, 0.7}));
  EXPECT_THAT(listed(a.words[2].phones),
              ElementsAre(Phone{"R", 0.9, 1.0}, Phone{"EH", 1.0, 1.1}, Phone{"D", 1.1, 1.2}));
}

TEST(EventAligner, WordEventsInsideOneTokenMakeOneWordNamedByTheToken) {
  // eSpeak reads "1999" as three words, all pointing into the token; positions count code
  // points, so the "é" before it is one character.
  EventAligner aligner("Café \"1999\" e-mail.", kRate);
  aligner.word(1, 4);
  aligner.phoneme("k", 0);
  aligner.word(8, 4);
  aligner.phoneme("n", 10);
  aligner.word(9, 4);
  aligner.phoneme("aI", 20);
  aligner.word(9, 4);
  aligner.phoneme("n", 30);
  aligner.word(14, 1);
  aligner.phoneme("i:", 40);
  aligner.phoneme("m", 50);
  aligner.finish(60);
  const phonetics::Alignment a = aligner.take_alignment();
  ASSERT_EQ(a.words.size(), 3u);
  EXPECT_EQ(a.words[0].word, "café");
  EXPECT_EQ(a.words[1].word, "1999");
  EXPECT_EQ(a.words[1].phones.size(), 3u);
  EXPECT_EQ(a.words[2].word, "e-mail");
  EXPECT_EQ(a.words[2].phones.size(), 2u);
}

TEST(EventAligner, APhoneWithoutDurationSharesThePreviousPhonesTimeInItsWord) {
  // eSpeak's "all": the l's event comes at the same sample as the pause after it.
  EventAligner aligner("all", kRate);
  aligner.word(1, 3);
  const auto first = aligner.phoneme("O:", 0);  // at sample 0: no leading silence
  EXPECT_TRUE(first.empty());
  EXPECT_TRUE(aligner.phoneme("l", 40).empty());   // AO ended but is held: L may need a share
  EXPECT_TRUE(aligner.phoneme("_:", 40).empty());  // L lasted nothing: it shares AO's time
  const auto last = aligner.finish(50);
  EXPECT_EQ(last.size(), 3u);
  const phonetics::Alignment a = aligner.take_alignment();
  EXPECT_THAT(listed(a.phones), ElementsAre(Phone{"AO", 0, 0.2}, Phone{"L", 0.2, 0.4}, Phone{"SIL", 0.4, 0.5}));
  EXPECT_EQ(a.words[0].phones.size(), 2u);
}

TEST(EventAligner, SilenceWithoutDurationIsDroppedAndAcrossWordsNothingIsShared) {
  EventAligner aligner("a b", kRate);
  aligner.word(1, 1);
  aligner.phoneme("@", 0);
  aligner.phoneme("_", 30);  // lasts nothing
  aligner.word(3, 1);
  aligner.phoneme("b", 30);  // lasts nothing, and the phone before is another word's
  aligner.phoneme("i:", 30);
  aligner.finish(60);
  const phonetics::Alignment a = aligner.take_alignment();
  EXPECT_THAT(listed(a.phones), ElementsAre(Phone{"AH", 0, 0.3}, Phone{"IY", 0.3, 0.6}));
  EXPECT_DOUBLE_EQ(a.duration, 0.6);
}

TEST(EventAligner, AnUnknownPhonemeFallsBackByArticulationNamingItsWord) {
  // English: "o:" is Russian's, outside the English table; in French, "t{" has a character
  // eSpeak's notation lacks. Each is noted once, with the first word it came in.
  for (const auto& [language, mnemonic, phone] : {std::tuple{"en-us", "o:", "UH"}, std::tuple{"fr", "t{", "T"}}) {
    EventAligner aligner("da Moskva moskva", kRate, language);
    aligner.word(1, 2);
    aligner.phoneme("d", 0);
    aligner.phoneme("a", 10);
    aligner.word(4, 6);
    aligner.phoneme(mnemonic, 20);
    aligner.word(11, 6);
    aligner.phoneme(mnemonic, 30);
    aligner.finish(40);
    ASSERT_EQ(aligner.fallbacks().size(), 1u) << language;
    EXPECT_THAT(aligner.fallbacks()[0], ::testing::HasSubstr("'" + std::string(mnemonic) + "' in 'moskva'"));
    EXPECT_THAT(aligner.fallbacks()[0], ::testing::HasSubstr(std::string("spoken as ") + phone));
    const phonetics::Alignment alignment = aligner.take_alignment();
    ASSERT_EQ(alignment.words.size(), 3u);
    EXPECT_EQ(phonetics::phone_name(alignment.words[1].phones.at(0).phone), phone);
  }
}

TEST(EventAligner, LanguageSwitchesChangeTheTable) {
  // A French voice reading an English word: eSpeak marks the switch; "a" is then English's AE.
  EventAligner aligner("la cat", kRate, "fr");
  aligner.word(1, 2);
  aligner.phoneme("l", 0);
  aligner.phoneme("a", 10);
  aligner.word(4, 3);
  aligner.phoneme("(en)", 20);
  aligner.phoneme("k", 20);
  aligner.phoneme("a", 30);
  aligner.phoneme("(fr)", 40);
  aligner.phoneme("t", 40);
  aligner.finish(50);
  EXPECT_TRUE(aligner.fallbacks().empty());
  std::vector<std::string> phones;
  for (const auto& p : aligner.take_alignment().phones) phones.emplace_back(phonetics::phone_name(p.phone));
  EXPECT_THAT(phones, ElementsAre("L", "AA", "K", "AE", "T"));
}

// A millisecond a sample: `loud` and `silent` stretches of audio.
constexpr int kMilliRate = 1000;
void feed(EventAligner& aligner, std::int64_t count, bool silent) {
  const std::vector<std::int16_t> samples(static_cast<std::size_t>(count), silent ? 0 : 3000);
  aligner.audio(samples);
}

TEST(EventAligner, AVoicelessClosureStartsWhereItsSilenceDoes) {
  // "a pa, a ba" as eSpeak makes it: the p's event at its release, after 40 ms of silence; the
  // aspiration's silence before the vowel stays the p's; b's voiced closure is heard, so its
  // event is its start; after a pause a stop keeps its event's time.
  EventAligner aligner("a pa, pa ba", kMilliRate);
  aligner.word(1, 1);
  feed(aligner, 100, false);  // a
  feed(aligner, 40, true);    // p's closure
  feed(aligner, 10, false);   // p's release
  feed(aligner, 10, true);    // p's aspiration, silent
  aligner.phoneme("a", 0);
  aligner.word(3, 3);
  aligner.phoneme("p", 140);
  feed(aligner, 100, false);  // a
  aligner.phoneme("a", 160);
  feed(aligner, 60, true);  // pause
  aligner.phoneme("_:", 260);
  feed(aligner, 20, false);  // p's release
  aligner.word(7, 2);
  aligner.phoneme("p", 320);
  aligner.phoneme("a", 340);
  feed(aligner, 100, false);  // a, b's voiced closure, a
  aligner.word(10, 2);
  aligner.phoneme("b", 400);
  aligner.phoneme("a", 420);
  aligner.finish(460);
  EXPECT_THAT(
      listed(aligner.take_alignment().phones),
      ElementsAre(Phone{"AE", 0, 0.1}, Phone{"P", 0.1, 0.16}, Phone{"AE", 0.16, 0.26}, Phone{"SIL", 0.26, 0.32},
                  Phone{"P", 0.32, 0.34}, Phone{"AE", 0.34, 0.4}, Phone{"B", 0.4, 0.42}, Phone{"AE", 0.42, 0.46}));
}

TEST(EventAligner, AClosureWhoseSilenceEndsAsTheAudioDoesStartsThereToo) {
  // The release's event can come with the last silent sample of a callback's audio.
  EventAligner aligner("at", kMilliRate);
  aligner.word(1, 2);
  feed(aligner, 80, false);
  aligner.phoneme("a", 0);
  feed(aligner, 30, true);
  aligner.phoneme("t", 110);
  feed(aligner, 20, false);
  aligner.finish(130);
  EXPECT_THAT(listed(aligner.take_alignment().phones), ElementsAre(Phone{"AE", 0, 0.08}, Phone{"T", 0.08, 0.13}));
}

TEST(EventAligner, EarlyTakeIsAnError) {
  EventAligner aligner("x", kRate);
  EXPECT_THROW(aligner.take_alignment(), Error);
  aligner.phoneme("a", 50);
  EXPECT_EQ(aligner.last_event_sample(), 50);
  EXPECT_THROW(aligner.finish(40), Error);  // audio shorter than the events: the caller pads
}

}  // namespace
}  // namespace lipmotion::synth
