#include "align/boundary_corrections.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "core/error.hpp"

namespace lipmotion::align {
namespace {

constexpr double kFrame = 0.01;

// An alignment of words (name, phones with their end times) between leading and trailing SIL.
// `pause_after` puts a SIL of `pause` seconds after that word.
struct WordSpec {
  const char* word;
  std::vector<std::pair<phonetics::PhoneId, double>> phones;  // phone, end time
};
phonetics::Alignment make_alignment(double lead_in, const std::vector<WordSpec>& words, double duration) {
  phonetics::Alignment a;
  a.duration = duration;
  a.phones.push_back({phonetics::kSilence, 0.0, lead_in});
  double t = lead_in;
  for (const WordSpec& spec : words) {
    phonetics::WordInterval w{spec.word, t, t, {}};
    for (const auto& [phone, end] : spec.phones) {
      if (end - t > 1e-9 && phone == phonetics::kSilence) {  // a pause before the word
        a.phones.push_back({phonetics::kSilence, t, end});
        w.start = end;
        t = end;
        continue;
      }
      w.phones.push_back({phone, t, end});
      a.phones.push_back({phone, t, end});
      t = end;
    }
    w.end = t;
    a.words.push_back(w);
  }
  a.phones.push_back({phonetics::kSilence, t, duration});
  return a;
}

const phonetics::PhoneId B = phonetics::parse_phone("B"), IH = phonetics::parse_phone("IH"),
                         N = phonetics::parse_phone("N"), L = phonetics::parse_phone("L"),
                         UW = phonetics::parse_phone("UW");

phonetics::Alignment bin_blue(double lead_in, double n_end, double l_end, double uw_end) {
  return make_alignment(lead_in,
                        {{"bin", {{B, lead_in + 0.05}, {IH, lead_in + 0.10}, {N, n_end}}},
                         {"blue", {{B, n_end + 0.06}, {L, l_end}, {UW, uw_end}}}},
                        1.0);
}

TEST(BoundaryCorrections, LearnsTheMedianOffsetPerPhonePair) {
  // The aligner ends "bin" (N|B) 20 ms before the reference in two utterances and 30 ms in a third:
  // median 20 ms. The first word's start (SIL|B) is 10 ms late each time: shift -10 ms.
  std::vector<phonetics::Alignment> aligned, references;
  const double lateness[] = {0.02, 0.02, 0.03};
  for (double late : lateness) {
    aligned.push_back(bin_blue(0.30, 0.50, 0.62, 0.80));
    phonetics::Alignment ref = bin_blue(0.29, 0.50 + late, 0.62 + late, 0.80);
    references.push_back(ref);
  }
  const BoundaryCorrections c = BoundaryCorrections::learn(aligned, references, kFrame);
  ASSERT_EQ(c.shifts().count({N, B}), 1u);
  EXPECT_NEAR(c.shifts().at({N, B}).seconds, 0.02, 1e-9);
  EXPECT_EQ(c.shifts().at({N, B}).count, 6u);  // the end of "bin" and the start of "blue" in each
  EXPECT_NEAR(c.shifts().at({phonetics::kSilence, B}).seconds, -0.01, 1e-9);
  EXPECT_NEAR(c.shifts().at({UW, phonetics::kSilence}).seconds, 0.0, 1e-9);
  EXPECT_EQ(c.shifts().count({B, IH}), 0u);  // inside a word: references have no phone times
}

TEST(BoundaryCorrections, ApplyMovesWordBoundariesAndTheirPhones) {
  BoundaryCorrections c;
  c.set({N, B}, {0.02, 10});
  c.set({phonetics::kSilence, B}, {-0.01, 10});
  phonetics::Alignment a = bin_blue(0.30, 0.50, 0.62, 0.80);
  c.apply(a, kFrame);
  ASSERT_EQ(a.words.size(), 2u);
  EXPECT_NEAR(a.words[0].start, 0.29, 1e-9);
  EXPECT_NEAR(a.words[0].end, 0.52, 1e-9);
  EXPECT_NEAR(a.words[1].start, 0.52, 1e-9);
  EXPECT_NEAR(a.words[1].end, 0.80, 1e-9);
  EXPECT_NEAR(a.words[0].phones.back().end, 0.52, 1e-9);
  EXPECT_NEAR(a.words[1].phones.front().start, 0.52, 1e-9);
  EXPECT_NEAR(a.phones.front().end, 0.29, 1e-9);
  // The file is still covered without gaps.
  for (std::size_t i = 1; i < a.phones.size(); ++i) EXPECT_NEAR(a.phones[i].start, a.phones[i - 1].end, 1e-12);
  EXPECT_NEAR(a.phones.back().end, 1.0, 1e-12);
}

TEST(BoundaryCorrections, ApplyKeepsEveryPhoneAtLeastOneFrame) {
  BoundaryCorrections c;
  c.set({N, B}, {0.08, 10});                     // would swallow blue's B (60 ms)
  c.set({phonetics::kSilence, B}, {-0.05, 10});  // would swallow the 30 ms of leading silence
  phonetics::Alignment a = bin_blue(0.03, 0.50, 0.62, 0.80);
  c.apply(a, kFrame);
  EXPECT_NEAR(a.phones.front().end, 0.01, 1e-9);  // one frame of SIL left
  EXPECT_NEAR(a.words[1].start, 0.55, 1e-9);      // B keeps one frame
  for (const phonetics::PhoneInterval& p : a.phones) EXPECT_GE(p.end - p.start, kFrame - 1e-9);
}

TEST(BoundaryCorrections, PausesBetweenWordsAreTheirOwnContext) {
  // "bin", 100 ms pause, "blue": the boundaries are N|SIL and SIL|B, not N|B.
  phonetics::Alignment a = make_alignment(0.30,
                                          {{"bin", {{B, 0.35}, {IH, 0.40}, {N, 0.50}}},
                                           {"blue", {{phonetics::kSilence, 0.60}, {B, 0.66}, {L, 0.72}, {UW, 0.80}}}},
                                          1.0);
  BoundaryCorrections c;
  c.set({N, B}, {0.03, 10});
  c.set({N, phonetics::kSilence}, {0.02, 10});
  c.set({phonetics::kSilence, B}, {-0.01, 10});
  c.apply(a, kFrame);
  EXPECT_NEAR(a.words[0].end, 0.52, 1e-9);
  EXPECT_NEAR(a.words[1].start, 0.59, 1e-9);
  EXPECT_NEAR(a.words[0].start, 0.29, 1e-9);
}

// "w1 w2" with the phones N | S at the junction (N ends at `junction`), between 0.30 and 0.90.
phonetics::Alignment n_then_s(const char* w1, const char* w2, double junction) {
  return make_alignment(
      0.30, {{w1, {{IH, 0.40}, {N, junction}}}, {w2, {{phonetics::parse_phone("S"), 0.80}, {UW, 0.90}}}}, 1.2);
}

TEST(BoundaryCorrections, AFrequentWordPairHasItsOwnCorrection) {
  // The same phone pair N|S: "seven soon" is 60 ms later in the references (3 utterances), "one
  // soon" 10 ms (2 utterances). The phone pair takes the median of all ten errors (10 ms); the
  // word pairs met at least 6 times (2 errors per junction) take their own.
  const PhonePair n_s{N, phonetics::parse_phone("S")};
  std::vector<phonetics::Alignment> aligned, references;
  for (int i = 0; i < 3; ++i) {
    aligned.push_back(n_then_s("seven", "soon", 0.50));
    references.push_back(n_then_s("seven", "soon", 0.56));
  }
  for (int i = 0; i < 2; ++i) {
    aligned.push_back(n_then_s("one", "soon", 0.50));
    references.push_back(n_then_s("one", "soon", 0.51));
  }
  BoundaryCorrectionOptions options;
  options.max_shift = 0.1;
  options.word_pair_min_count = 6;
  const BoundaryCorrections c = BoundaryCorrections::learn(aligned, references, kFrame, options);
  EXPECT_NEAR(c.shifts().at(n_s).seconds, 0.06, 1e-9);  // median of six 60 ms and four 10 ms errors
  EXPECT_EQ(c.shifts().at(n_s).count, 10u);
  ASSERT_EQ(c.word_pair_shifts().count({"seven", "soon"}), 1u);
  EXPECT_NEAR(c.word_pair_shifts().at({"seven", "soon"}).seconds, 0.06, 1e-9);
  EXPECT_EQ(c.word_pair_shifts().at({"seven", "soon"}).count, 6u);
  EXPECT_EQ(c.word_pair_shifts().count({"one", "soon"}), 0u);  // 4 errors: below the count
  EXPECT_EQ(c.word_pair_shifts().count({"", "seven"}), 0u);    // the edges' pairs: 3 each
  ASSERT_EQ(c.word_pair_shifts().count({"", "one"}), 0u);
  options.word_pair_min_count = 4;
  const BoundaryCorrections lower = BoundaryCorrections::learn(aligned, references, kFrame, options);
  EXPECT_NEAR(lower.word_pair_shifts().at({"one", "soon"}).seconds, 0.01, 1e-9);
  options.word_pair_min_count = 0;
  EXPECT_TRUE(BoundaryCorrections::learn(aligned, references, kFrame, options).word_pair_shifts().empty());
}

TEST(BoundaryCorrections, TheWordPairsShiftTakesThePhonePairsPlace) {
  const PhonePair n_s{N, phonetics::parse_phone("S")};
  BoundaryCorrections c;
  c.set(n_s, {0.01, 10});
  c.set(WordPair{"Seven", "SOON"}, {0.06, 6});  // kept lower case
  c.set(WordPair{"", "seven"}, {-0.02, 6});     // the first word's start, after the leading SIL
  EXPECT_EQ(c.word_pair_shifts().count({"seven", "soon"}), 1u);
  phonetics::Alignment seven = n_then_s("seven", "soon", 0.50), one = n_then_s("One", "soon", 0.50);
  c.apply(seven, kFrame);
  c.apply(one, kFrame);
  EXPECT_NEAR(seven.words[0].end, 0.56, 1e-9);
  EXPECT_NEAR(seven.words[1].start, 0.56, 1e-9);
  EXPECT_NEAR(seven.words[0].start, 0.28, 1e-9);
  EXPECT_NEAR(one.words[0].end, 0.51, 1e-9);  // no word pair: the phone pair's
  EXPECT_NEAR(one.words[0].start, 0.30, 1e-9);
  const std::vector<WordBoundary> boundaries = word_boundaries(seven);
  ASSERT_EQ(boundaries.size(), 3u);  // SIL|IH, N|S, UW|SIL
  EXPECT_EQ(word_pair_at(seven, boundaries[0]), (WordPair{"", "seven"}));
  EXPECT_EQ(word_pair_at(seven, boundaries[1]), (WordPair{"seven", "soon"}));
  EXPECT_EQ(word_pair_at(seven, boundaries[2]), (WordPair{"soon", ""}));
  EXPECT_NEAR(c.shift_at(seven, boundaries[2]), 0.0, 1e-12);  // neither pair known
  EXPECT_THROW(c.set(WordPair{"a", "b"}, {std::nan(""), 1}), Error);
}

TEST(BoundaryCorrections, CapsAndMinimumCounts) {
  std::vector<phonetics::Alignment> aligned{bin_blue(0.30, 0.50, 0.62, 0.80), bin_blue(0.30, 0.50, 0.62, 0.80)};
  std::vector<phonetics::Alignment> references{bin_blue(0.10, 0.50, 0.62, 0.80), bin_blue(0.10, 0.50, 0.62, 0.80)};
  BoundaryCorrectionOptions options;
  options.max_shift = 0.05;
  BoundaryCorrections c = BoundaryCorrections::learn(aligned, references, kFrame, options);
  EXPECT_NEAR(c.shifts().at({phonetics::kSilence, B}).seconds, -0.05, 1e-9);  // 200 ms capped
  options.min_count = 3;
  c = BoundaryCorrections::learn(aligned, references, kFrame, options);
  EXPECT_EQ(c.shifts().count({phonetics::kSilence, B}), 0u);
  EXPECT_EQ(c.shifts().count({N, B}), 1u);  // 4 samples: two per utterance
}

TEST(BoundaryCorrections, UtterancesWithOtherWordsAreSkipped) {
  std::vector<phonetics::Alignment> aligned{bin_blue(0.30, 0.50, 0.62, 0.80)};
  phonetics::Alignment ref = bin_blue(0.10, 0.50, 0.62, 0.80);
  ref.words[1].word = "green";
  std::vector<phonetics::Alignment> references{ref};
  EXPECT_TRUE(BoundaryCorrections::learn(aligned, references, kFrame).empty());
}

TEST(BoundaryCorrections, BadInputsAreErrors) {
  std::vector<phonetics::Alignment> one{bin_blue(0.30, 0.50, 0.62, 0.80)};
  std::vector<phonetics::Alignment> none;
  EXPECT_THROW(BoundaryCorrections::learn(one, none, kFrame), Error);
  EXPECT_THROW(BoundaryCorrections::learn(one, one, 0.0), Error);
  BoundaryCorrectionOptions options;
  options.min_count = 0;
  EXPECT_THROW(BoundaryCorrections::learn(one, one, kFrame, options), UsageError);
  BoundaryCorrections c;
  EXPECT_THROW(c.set({N, B}, {std::nan(""), 1}), Error);
  phonetics::Alignment broken = bin_blue(0.30, 0.50, 0.62, 0.80);
  broken.words[1].start = 0.555;  // not on a phone boundary
  c.set({N, B}, {0.01, 5});
  EXPECT_THROW(c.apply(broken, kFrame), Error);
}

}  // namespace
}  // namespace lipmotion::align
