// The speaker's own consonants for another language's phonemes (synth/face_phones.hpp): the
// table with the consonants' and vowels' openness put on its scale from the openings measured on
// the speaker's tracked frames (the shipped speaker's mouth calibration).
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

std::array<bool, phonetics::kPhoneCount> fitted_by(const dynamics::DynamicsModel& model) {
  std::array<bool, phonetics::kPhoneCount> fitted{};
  for (std::size_t p = 0; p < phonetics::kPhoneCount; ++p) fitted[p] = model.parents()[p] == p;
  return fitted;
}

TEST(FacePhones, PhonesWithFewFramesKeepTheTablesOpenness) {
  exports::MouthCalibration calibration;
  calibration.phones[id("P")] = {100, 0.04};
  calibration.phones[id("AA")] = {100, 0.14};
  calibration.phones[id("S")] = {kMeasuredPhoneFrames, 0.09};
  calibration.phones[id("K")] = {kMeasuredPhoneFrames - 1, 0.14};  // too rare to trust
  calibration.phones[id("T")] = {100, 0.09};
  auto fitted = none();
  for (const char* p : {"P", "AA", "S", "K"}) fitted[id(p)] = true;  // T backed off
  const phonetics::PhoneArticulations table = speaker_articulations(calibration, fitted);
  EXPECT_NEAR(table[id("S")].openness, 0.5, 1e-12);
  EXPECT_EQ(table[id("K")].openness, phonetics::articulation(id("K")).openness);
  EXPECT_EQ(table[id("T")].openness, phonetics::articulation(id("T")).openness);
  // A calibration without phones (version 1) leaves the table as it is.
  const phonetics::PhoneArticulations unmeasured = speaker_articulations(exports::MouthCalibration{}, fitted);
  for (std::size_t p = 0; p < phonetics::kPhoneCount; ++p)
    EXPECT_EQ(phonetics::articulatory_distance(unmeasured[p], phonetics::phone_articulations()[p]), 0.0);
}

TEST(FacePhones, TheShippedSpeakersMouthShapesComeFromHisTrackedFrames) {
  const auto model = dynamics::load_model(testing::shipped_model_file("dpds.json"));
  const auto aam = face::AamModel::load(testing::shipped_model_file("face.aam"));
  const exports::MouthCalibration calibration =
      exports::load_calibration_for(aam, testing::shipped_model_file("face.aam"));
  const auto fitted = fitted_by(*model);
  for (std::size_t p = 0; p < phonetics::kPhoneCount; ++p) {
    if (!fitted[p] || p == phonetics::kBreath) continue;
    EXPECT_GE(calibration.phones[p].frames, kMeasuredPhoneFrames)
        << phonetics::phone_name(static_cast<phonetics::PhoneId>(p));
  }
  // His tracked open vowels open the mouth more than his lips' closures.
  for (const char* vowel : {"AA", "AE", "EH"})
    for (const char* closure : {"P", "B"})
      EXPECT_GT(calibration.phones[id(vowel)].opening, calibration.phones[id(closure)].opening + 0.03)
          << vowel << closure;
  const phonetics::PhoneArticulations table = speaker_articulations(calibration, fitted);
  for (std::size_t p = 0; p < phonetics::kPhoneCount; ++p) {
    EXPECT_GE(table[p].openness, 0.0);
    EXPECT_LE(table[p].openness, 1.0);
  }
  // speak_as_speaker takes these for the phones he was fitted on.
  SpeechOptions speech;
  speak_as_speaker(speech, *model, &calibration);
  EXPECT_EQ(speech.face_phones, fitted);
  for (std::size_t p = 0; p < phonetics::kPhoneCount; ++p)
    EXPECT_EQ(phonetics::articulatory_distance(speech.face_articulations[p], table[p]), 0.0);
  speak_as_speaker(speech, *model, nullptr);
  for (std::size_t p = 0; p < phonetics::kPhoneCount; ++p)
    EXPECT_EQ(phonetics::articulatory_distance(speech.face_articulations[p], phonetics::phone_articulations()[p]), 0.0);
}

}  // namespace
}  // namespace lipmotion::synth
