#include "synth/espeak_phones.hpp"

#include <set>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "core/error.hpp"

namespace lipmotion::synth {
namespace {

using ::testing::ElementsAre;

std::vector<std::string_view> names(std::string_view mnemonic) {
  std::vector<std::string_view> out;
  for (const PhoneId id : espeak_phones(mnemonic)) out.push_back(phone_name(id));
  return out;
}

TEST(EspeakPhones, EveryKnownMnemonicMapsToPhonesOfTheSet) {
  const auto known = known_espeak_phonemes();
  EXPECT_GE(known.size(), 70u);
  EXPECT_EQ(std::set<std::string_view>(known.begin(), known.end()).size(), known.size()) << "a mnemonic twice";
  std::set<PhoneId> reached;
  for (const auto mnemonic : known) {
    for (const PhoneId id : espeak_phones(mnemonic)) {
      EXPECT_LT(id, kPhoneCount) << mnemonic;
      reached.insert(id);
    }
  }
  // Every phone but breath (eSpeak has none) is something eSpeak can say.
  EXPECT_EQ(reached.size(), kPhoneCount - 1);
  EXPECT_EQ(reached.count(kBreath), 0u);
}

TEST(EspeakPhones, FollowsCmudictConventions) {
  EXPECT_THAT(names("tS"), ElementsAre("CH"));
  EXPECT_THAT(names("dZ"), ElementsAre("JH"));
  EXPECT_THAT(names("T"), ElementsAre("TH"));
  EXPECT_THAT(names("D"), ElementsAre("DH"));
  EXPECT_THAT(names("S"), ElementsAre("SH"));
  EXPECT_THAT(names("Z"), ElementsAre("ZH"));
  EXPECT_THAT(names("N"), ElementsAre("NG"));
  EXPECT_THAT(names("j"), ElementsAre("Y"));
  EXPECT_THAT(names("h"), ElementsAre("HH"));
  EXPECT_THAT(names("@"), ElementsAre("AH"));
  EXPECT_THAT(names("a#"), ElementsAre("AH"));
  EXPECT_THAT(names("V"), ElementsAre("AH"));
  EXPECT_THAT(names("3:"), ElementsAre("ER"));
  EXPECT_THAT(names("3"), ElementsAre("ER"));
  EXPECT_THAT(names("aI"), ElementsAre("AY"));
  EXPECT_THAT(names("eI"), ElementsAre("EY"));
  EXPECT_THAT(names("oU"), ElementsAre("OW"));
  EXPECT_THAT(names("aU"), ElementsAre("AW"));
  EXPECT_THAT(names("OI"), ElementsAre("OY"));
  EXPECT_THAT(names("0"), ElementsAre("AA"));
  EXPECT_THAT(names("a"), ElementsAre("AE"));
  EXPECT_THAT(names("i"), ElementsAre("IY"));
  EXPECT_THAT(names("t#"), ElementsAre("T"));
  EXPECT_THAT(names("A@"), ElementsAre("AA", "R"));
  EXPECT_THAT(names("aI@"), ElementsAre("AY", "AH"));
  EXPECT_THAT(names("aI3"), ElementsAre("AY", "ER"));
  EXPECT_THAT(names("i@3"), ElementsAre("IH", "R"));
  EXPECT_THAT(names("@L"), ElementsAre("AH", "L"));
  EXPECT_THAT(names("n-"), ElementsAre("AH", "N"));
  EXPECT_TRUE(names(";").empty());
}

TEST(EspeakPhones, PausesAreSilence) {
  for (const auto pause : {"_", "_:", "_!", "_|"}) EXPECT_THAT(names(pause), ElementsAre("SIL")) << pause;
}

TEST(EspeakPhones, UnknownMnemonicIsAnErrorNamingIt) {
  try {
    espeak_phones("y#");
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_THAT(e.what(), ::testing::HasSubstr("'y#'"));
  }
  EXPECT_THROW(espeak_phones(""), Error);
}

TEST(EspeakPhones, RepeatedRIsAbsorbed) {
  const PhoneId r = parse_phone("R"), er = parse_phone("ER"), aa = parse_phone("AA");
  EXPECT_TRUE(absorbed_after(er, r));
  EXPECT_TRUE(absorbed_after(r, r));
  EXPECT_FALSE(absorbed_after(aa, r));
  EXPECT_FALSE(absorbed_after(r, aa));
}

}  // namespace
}  // namespace lipmotion::synth
