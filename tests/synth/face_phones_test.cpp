// The speaker's own consonants for another language's phonemes (synth/face_phones.hpp): held
// openings measured on the shipped speaker's face, and the table with the consonants' openness
// put on its scale from them.
#include "synth/face_phones.hpp"

#include <cmath>

#include <gtest/gtest.h>

#include "support/test_support.hpp"

namespace lipmotion::synth {
namespace {

phonetics::PhoneId id(const char* name) { return phonetics::parse_phone(name); }

std::array<bool, phonetics::kPhoneCount> none() {
  std::array<bool, phonetics::kPhoneCount> fitted{};
  return fitted;
}

TEST(FacePhones, ConsonantsAndVowelsTakeTheirMeasuredOpeningOnTheTablesScale) {
  std::array<double, phonetics::kPhoneCount> openings{};
  auto fitted = none();
  for (const char* p : {"P", "B", "M", "AA", "IY", "S", "K", "T", "D", "AY"}) fitted[id(p)] = true;
  openings[id("P")] = 0.03;
  openings[id("B")] = 0.05;
  openings[id("M")] = 0.04;   // the closures' mean: 0.04
  openings[id("AA")] = 0.14;  // the most open vowel
  openings[id("IY")] = 0.10;
  openings[id("S")] = 0.09;  // half way
  openings[id("K")] = 0.20;  // beyond the most open vowel: clamped
  openings[id("T")] = 0.01;  // below the closures: clamped
  openings[id("D")] = 0.04;
  openings[id("AY")] = 0.5;
  openings[id("G")] = 0.14;  // not fitted: the table's
  const phonetics::PhoneArticulations table = speaker_articulations(openings, fitted);
  EXPECT_NEAR(table[id("S")].openness, 0.5, 1e-12);
  EXPECT_EQ(table[id("K")].openness, 1.0);
  EXPECT_EQ(table[id("T")].openness, 0.0);
  EXPECT_NEAR(table[id("D")].openness, 0.0, 1e-12);
  EXPECT_NEAR(table[id("B")].openness, 0.1, 1e-12);
  EXPECT_EQ(table[id("P")].openness, 0.0);
  EXPECT_EQ(table[id("G")].openness, phonetics::articulation(id("G")).openness);
  // Monophthongs too: the most open is 1.
  EXPECT_EQ(table[id("AA")].openness, 1.0);
  EXPECT_NEAR(table[id("IY")].openness, 0.6, 1e-12);
  // Diphthongs and silence keep the table's entries; so does everything but openness.
  for (const char* p : {"AY", "SIL"})
    EXPECT_EQ(phonetics::articulatory_distance(table[id(p)], phonetics::articulation(id(p))), 0.0) << p;
  EXPECT_EQ(table[id("IY")].place, phonetics::articulation(id("IY")).place);
  EXPECT_EQ(table[id("S")].place, phonetics::articulation(id("S")).place);
  EXPECT_EQ(table[id("S")].rounding, phonetics::articulation(id("S")).rounding);
}

TEST(FacePhones, WithoutClosuresOrVowelsOrARangeTheTableStays) {
  std::array<double, phonetics::kPhoneCount> openings{};
  openings.fill(0.1);
  auto fitted = none();
  fitted[id("AA")] = fitted[id("S")] = true;  // no bilabial closure
  auto same = [](const phonetics::PhoneArticulations& a) {
    for (std::size_t p = 0; p < phonetics::kPhoneCount; ++p)
      if (phonetics::articulatory_distance(a[p], phonetics::phone_articulations()[p]) != 0.0) return false;
    return true;
  };
  EXPECT_TRUE(same(speaker_articulations(openings, fitted)));
  fitted = none();
  fitted[id("P")] = fitted[id("S")] = true;  // no vowel
  EXPECT_TRUE(same(speaker_articulations(openings, fitted)));
  fitted[id("AA")] = true;  // the vowel opens no more than the closure
  EXPECT_TRUE(same(speaker_articulations(openings, fitted)));
  EXPECT_TRUE(same(speaker_articulations(openings, none())));
}

TEST(FacePhones, TheShippedSpeakersHeldPhonesOpenAsTheyShould) {
  const auto model = dynamics::load_model(testing::shipped_model_file("dpds.json"));
  const auto aam = face::AamModel::load(testing::shipped_model_file("face.aam"));
  const auto openings = held_phone_openings(*model, aam, dynamics::Generation::motion_filtered);
  for (std::size_t p = 0; p < phonetics::kPhoneCount; ++p) {
    if (model->parents()[p] != p) {
      EXPECT_EQ(openings[p], 0.0) << phonetics::phone_name(static_cast<phonetics::PhoneId>(p));
      continue;
    }
    EXPECT_TRUE(std::isfinite(openings[p])) << phonetics::phone_name(static_cast<phonetics::PhoneId>(p));
  }
  // Open vowels open the mouth more than the lips' closures do.
  for (const char* vowel : {"AA", "AE", "EH"})
    for (const char* closure : {"P", "B", "M"})
      EXPECT_GT(openings[id(vowel)], openings[id(closure)] + 0.03) << vowel << closure;
  // The speaker's own mapping: another language's consonants find his nearest by these.
  const phonetics::PhoneArticulations table = speaker_articulations(openings, [&] {
    std::array<bool, phonetics::kPhoneCount> fitted{};
    for (std::size_t p = 0; p < phonetics::kPhoneCount; ++p) fitted[p] = model->parents()[p] == p;
    return fitted;
  }());
  for (std::size_t p = 0; p < phonetics::kPhoneCount; ++p) {
    EXPECT_GE(table[p].openness, 0.0);
    EXPECT_LE(table[p].openness, 1.0);
  }
}

}  // namespace
}  // namespace lipmotion::synth
