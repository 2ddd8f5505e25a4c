// Word boundaries moved to their posterior medians, on hand-made distributions (the posteriors
// themselves are checked against path enumeration in hmm_algorithms_test.cpp).
#include "align/boundary_refinement.hpp"

#include <gtest/gtest.h>

#include <vector>

namespace lipmotion::align {
namespace {

constexpr double kFrame = 0.01;

TEST(PosteriorBoundaries, MedianIsTheFirstFrameReachingHalfTheMass) {
  EXPECT_EQ(median_boundary({0.2, 0.2, 0.6}), 2);
  EXPECT_EQ(median_boundary({0.0, 0.5, 0.5}), 1);
  EXPECT_EQ(median_boundary({0.1, 0.3, 0.4, 0.2}), 2);
  EXPECT_EQ(median_boundary({2.0, 2.0, 2.0, 2.0}), 1);  // unnormalised mass: half of it
  EXPECT_EQ(median_boundary({0.0, 0.0, 0.0, 1.0}), 3);
}

// SIL | bin: B IH N | blue: B L UW | SIL over 1 s; word boundaries at 0.30, 0.50 and 0.80.
phonetics::Alignment bin_blue() {
  const phonetics::PhoneId B = phonetics::parse_phone("B"), IH = phonetics::parse_phone("IH"),
                           N = phonetics::parse_phone("N"), L = phonetics::parse_phone("L"),
                           UW = phonetics::parse_phone("UW");
  phonetics::Alignment a;
  a.duration = 1.0;
  a.phones = {{phonetics::kSilence, 0.0, 0.30},
              {B, 0.30, 0.35},
              {IH, 0.35, 0.40},
              {N, 0.40, 0.50},
              {B, 0.50, 0.56},
              {L, 0.56, 0.62},
              {UW, 0.62, 0.80},
              {phonetics::kSilence, 0.80, 1.0}};
  a.words = {{"bin", 0.30, 0.50, {a.phones.begin() + 1, a.phones.begin() + 4}},
             {"blue", 0.50, 0.80, {a.phones.begin() + 4, a.phones.begin() + 7}}};
  return a;
}

std::vector<double> spike(int frame, int frames = 100) {
  std::vector<double> p(static_cast<std::size_t>(frames) + 1, 0.0);
  p[static_cast<std::size_t>(frame)] = 1.0;
  return p;
}

TEST(PosteriorBoundaries, WordBoundariesMoveToTheirMedians) {
  phonetics::Alignment a = bin_blue();
  WordBoundaryPosteriors posteriors;
  std::vector<double> spread(101, 0.0);
  spread[27] = 0.3, spread[29] = 0.3, spread[31] = 0.4;  // median 29
  posteriors.starts = {spread, spike(53)};
  // The end of "bin" is the start of "blue": the start's posterior decides.
  posteriors.ends = {spike(40), spike(84)};
  move_to_posterior_medians(a, posteriors, kFrame);
  EXPECT_NEAR(a.words[0].start, 0.29, 1e-9);
  EXPECT_NEAR(a.words[0].end, 0.53, 1e-9);
  EXPECT_NEAR(a.words[1].start, 0.53, 1e-9);
  EXPECT_NEAR(a.words[1].end, 0.84, 1e-9);
  EXPECT_NEAR(a.phones[0].end, 0.29, 1e-9);
  EXPECT_NEAR(a.phones[3].end, 0.53, 1e-9);
  EXPECT_NEAR(a.phones[4].start, 0.53, 1e-9);
  EXPECT_NEAR(a.phones[7].start, 0.84, 1e-9);
  EXPECT_NEAR(a.phones[7].end, 1.0, 1e-9);
  EXPECT_NEAR(a.words[1].phones.front().start, 0.53, 1e-9);
  EXPECT_NEAR(a.words[1].phones.back().end, 0.84, 1e-9);
  // Inner phone boundaries stay where they were.
  EXPECT_NEAR(a.phones[1].end, 0.35, 1e-9);
  EXPECT_NEAR(a.phones[5].start, 0.56, 1e-9);
}

TEST(PosteriorBoundaries, EveryPhoneKeepsAFrame) {
  phonetics::Alignment a = bin_blue();
  WordBoundaryPosteriors posteriors;
  posteriors.starts = {spike(0), spike(70)};  // beyond the end of blue's B (0.56)
  posteriors.ends = {spike(70), spike(100)};  // into the end of the audio
  move_to_posterior_medians(a, posteriors, kFrame);
  EXPECT_NEAR(a.phones[0].end, 0.01, 1e-9);
  EXPECT_NEAR(a.words[1].start, 0.55, 1e-9);
  EXPECT_NEAR(a.words[1].end, 0.99, 1e-9);
  for (const phonetics::PhoneInterval& p : a.phones) EXPECT_GE(p.end - p.start, kFrame - 1e-9);
}

TEST(PosteriorBoundaries, PosteriorsOfAnotherSentenceChangeNothing) {
  phonetics::Alignment a = bin_blue();
  WordBoundaryPosteriors posteriors;
  posteriors.starts = {spike(10)};
  posteriors.ends = {spike(20)};
  move_to_posterior_medians(a, posteriors, kFrame);
  EXPECT_NEAR(a.words[0].start, 0.30, 1e-9);
  EXPECT_NEAR(a.words[1].end, 0.80, 1e-9);
}

}  // namespace
}  // namespace lipmotion::align
