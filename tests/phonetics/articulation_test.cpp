#include "phonetics/articulation.hpp"

#include <gtest/gtest.h>

namespace lipmotion::phonetics {
namespace {

// The phones GRID s1's speaker says: all but ER HH NG OY SH UH ZH (and breath).
std::array<bool, kPhoneCount> grid_s1_phones() {
  std::array<bool, kPhoneCount> available{};
  available.fill(true);
  for (const char* missing : {"ER", "HH", "NG", "OY", "SH", "UH", "ZH", "BR"}) available[parse_phone(missing)] = false;
  return available;
}

std::string nearest_name(const char* phone, const std::array<bool, kPhoneCount>& available) {
  return std::string(phone_name(*nearest_phone(articulation(parse_phone(phone)), available)));
}

TEST(Articulation, PhonesGridLacksGoToTheirArticulatoryNeighbours) {
  const auto available = grid_s1_phones();
  EXPECT_EQ(nearest_name("SH", available), "CH");
  EXPECT_EQ(nearest_name("ZH", available), "JH");
  EXPECT_EQ(nearest_name("NG", available), "G");
  EXPECT_EQ(nearest_name("ER", available), "R");
  EXPECT_EQ(nearest_name("UH", available), "UW");
  EXPECT_EQ(nearest_name("HH", available), "AH");
  EXPECT_EQ(nearest_name("BR", available), "SIL");
}

TEST(Articulation, SecondChoicesFollowTheIssuesBackoffs) {
  auto available = grid_s1_phones();
  available[parse_phone("CH")] = available[parse_phone("JH")] = false;
  EXPECT_EQ(nearest_name("SH", available), "S");
  available[parse_phone("G")] = available[parse_phone("K")] = false;
  EXPECT_EQ(nearest_name("NG", available), "N");
}

// A speaker's measured mouth can put his alveolar stops far more open than a t is: the t still
// never shows closed lips, nor a p open ones, while the speaker has phones of both kinds.
TEST(Articulation, LipClosuresStayLipClosures) {
  PhoneArticulations table = phone_articulations();
  for (const char* open : {"T", "D", "N", "S", "Z", "TH", "DH", "L", "K", "G"}) table[parse_phone(open)].openness = 1.0;
  std::array<bool, kPhoneCount> available{};
  for (const char* p : {"P", "B", "T", "D", "N", "S", "Z", "TH", "DH", "L", "K", "G", "AA"})
    available[parse_phone(p)] = true;
  const Articulation t = articulation(parse_phone("T"));
  // P is nearest by distance alone ...
  PhoneId by_distance = parse_phone("T");
  for (std::size_t p = 0; p < kPhoneCount; ++p)
    if (available[p] && articulatory_distance(t, table[p]) < articulatory_distance(t, table[by_distance]))
      by_distance = static_cast<PhoneId>(p);
  ASSERT_EQ(phone_name(by_distance), "P");
  // ... but a tongue-tip closure goes to a phone made behind the lips.
  const PhoneId chosen = *nearest_phone(t, available, table);
  EXPECT_NE(articulation(chosen).place, 0.0) << phone_name(chosen);
  // A lip closure goes to a closure even when an open phone is nearer.
  table[parse_phone("B")].openness = 1.0;
  table[parse_phone("P")].openness = 1.0;
  Articulation p = articulation(parse_phone("P"));
  p.openness = 0.0;
  EXPECT_EQ(phone_name(*nearest_phone(p, available, table)), "P");
  // Without a phone of the allowed kind, the nearest of the others.
  std::array<bool, kPhoneCount> closures_only{};
  closures_only[parse_phone("P")] = closures_only[parse_phone("B")] = true;
  EXPECT_EQ(phone_name(*nearest_phone(t, closures_only, table)), "P");
  std::array<bool, kPhoneCount> no_closure{};
  no_closure[parse_phone("T")] = true;
  EXPECT_EQ(phone_name(*nearest_phone(articulation(parse_phone("M")), no_closure)), "T");
}

TEST(Articulation, DistanceIsAMetricOnThePhones) {
  for (std::size_t a = 0; a < kPhoneCount; ++a) {
    const Articulation& x = articulation(static_cast<PhoneId>(a));
    EXPECT_EQ(articulatory_distance(x, x), 0.0);
    for (std::size_t b = 0; b < kPhoneCount; ++b) {
      const Articulation& y = articulation(static_cast<PhoneId>(b));
      EXPECT_EQ(articulatory_distance(x, y), articulatory_distance(y, x));
      if (a == b) continue;
      EXPECT_GT(articulatory_distance(x, y), 0.0)
          << phone_name(static_cast<PhoneId>(a)) << phone_name(static_cast<PhoneId>(b));
    }
  }
  std::array<bool, kPhoneCount> none{};
  EXPECT_FALSE(nearest_phone(articulation(0), none).has_value());
}

TEST(Articulation, DiphthongsAndVocalicPhones) {
  const auto oy = diphthong_parts(parse_phone("OY"));
  ASSERT_TRUE(oy.has_value());
  EXPECT_EQ(phone_name(oy->first), "OW");
  EXPECT_EQ(phone_name(oy->second), "IY");
  EXPECT_FALSE(diphthong_parts(parse_phone("AA")).has_value());
  EXPECT_EQ(phone_name(kAspirate), "HH");
  for (const char* vocalic : {"AA", "IY", "ER", "OY", "W", "Y"})
    EXPECT_TRUE(is_vocalic(parse_phone(vocalic))) << vocalic;
  for (const char* other : {"HH", "L", "R", "M", "S", "SIL", "BR"})
    EXPECT_FALSE(is_vocalic(parse_phone(other))) << other;
  EXPECT_FALSE(is_vocalic(kNoPhone));
}

}  // namespace
}  // namespace lipmotion::phonetics

namespace lipmotion::phonetics {
namespace {

bool same_features(const Articulation& a, const Articulation& b) { return articulatory_distance(a, b) == 0.0; }

TEST(IpaArticulation, TheChartLandsOnThePhonesTable) {
  EXPECT_TRUE(same_features(vowel(Height::close, Backness::front, false), articulation(parse_phone("IY"))));
  EXPECT_TRUE(same_features(vowel(Height::open_mid, Backness::front, false), articulation(parse_phone("EH"))));
  EXPECT_TRUE(same_features(vowel(Height::open, Backness::back, false), articulation(parse_phone("AA"))));
  EXPECT_TRUE(same_features(vowel(Height::close, Backness::back, true), articulation(parse_phone("UW"))));
  EXPECT_TRUE(same_features(consonant(Place::bilabial, Manner::stop, true), articulation(parse_phone("B"))));
  EXPECT_TRUE(same_features(consonant(Place::alveolar, Manner::fricative, false), articulation(parse_phone("S"))));
  EXPECT_TRUE(same_features(consonant(Place::postalveolar, Manner::affricate, false), articulation(parse_phone("CH"))));
  EXPECT_TRUE(same_features(consonant(Place::labiodental, Manner::fricative, true), articulation(parse_phone("V"))));
  EXPECT_TRUE(same_features(consonant(Place::velar, Manner::nasal, true), articulation(parse_phone("NG"))));
  EXPECT_TRUE(same_features(consonant(Place::alveolar, Manner::lateral, true), articulation(parse_phone("L"))));
  EXPECT_TRUE(same_features(consonant(Place::labial_velar, Manner::approximant, true), articulation(parse_phone("W"))));
  EXPECT_TRUE(same_features(consonant(Place::glottal, Manner::fricative, false), articulation(parse_phone("HH"))));
  const Articulation trill = consonant(Place::alveolar, Manner::trill, true);
  EXPECT_TRUE(trill.rhotic);
  EXPECT_FALSE(consonant(Place::uvular, Manner::fricative, true).rhotic);
  EXPECT_TRUE(consonant(Place::uvular, Manner::fricative, true, true).rhotic);
}

std::vector<std::string> names(const std::vector<PhoneId>& phones) {
  std::vector<std::string> out;
  for (const PhoneId p : phones) out.emplace_back(phone_name(p));
  return out;
}

TEST(IpaArticulation, NearestPhonesOfASequence) {
  const Articulation a = vowel(Height::open, Backness::central, false);
  const Articulation i = vowel(Height::close, Backness::front, false);
  const Articulation o = vowel(Height::close_mid, Backness::back, true);
  const Articulation schwa = vowel(Height::mid, Backness::central, false);
  const Articulation k = consonant(Place::velar, Manner::stop, false);
  const auto all = all_phones();
  EXPECT_EQ(names(nearest_phones(std::vector{a, i}, all)), (std::vector<std::string>{"AY"}));          // one movement
  EXPECT_EQ(names(nearest_phones(std::vector{schwa}, all)), (std::vector<std::string>{"AH"}));         // not AY's mean
  EXPECT_EQ(names(nearest_phones(std::vector{k, a, a}, all)), (std::vector<std::string>{"K", "AA"}));  // repeats merge
  EXPECT_TRUE(nearest_phones({}, all).empty());
  // The speaker's phones only: without AY the two vowels are two phones; without UH, o is AO.
  auto fitted = all;
  fitted[parse_phone("AY")] = false;
  EXPECT_EQ(names(nearest_phones(std::vector{a, i}, fitted)), (std::vector<std::string>{"AA", "IY"}));
  EXPECT_EQ(names(nearest_phones(std::vector{o}, all)), (std::vector<std::string>{"UH"}));
  fitted[parse_phone("UH")] = false;
  EXPECT_EQ(names(nearest_phones(std::vector{o}, fitted)), (std::vector<std::string>{"AO"}));
  std::array<bool, kPhoneCount> silence_only{};
  silence_only[kSilence] = true;
  EXPECT_TRUE(nearest_phones(std::vector{a}, silence_only).empty());
}

}  // namespace
}  // namespace lipmotion::phonetics
