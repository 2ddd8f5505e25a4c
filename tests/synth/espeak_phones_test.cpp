#include "synth/espeak_phones.hpp"

#include <set>
#include <sstream>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "core/error.hpp"
#include "core/text.hpp"
#include "support/test_support.hpp"

namespace lipmotion::synth {
namespace {

using ::testing::ElementsAre;

std::vector<std::string_view> names(std::string_view mnemonic) {
  std::vector<std::string_view> out;
  for (const phonetics::PhoneId id : espeak_phones(mnemonic).phones) out.push_back(phonetics::phone_name(id));
  return out;
}

TEST(EspeakPhones, EveryKnownMnemonicMapsToPhonesOfTheSet) {
  const auto known = known_espeak_phonemes();
  EXPECT_GE(known.size(), 70u);
  EXPECT_EQ(std::set<std::string_view>(known.begin(), known.end()).size(), known.size()) << "a mnemonic twice";
  std::set<phonetics::PhoneId> reached;
  for (const auto mnemonic : known) {
    EXPECT_FALSE(espeak_phones(mnemonic).fallback) << mnemonic;
    for (const phonetics::PhoneId id : espeak_phones(mnemonic).phones) {
      EXPECT_LT(id, phonetics::kPhoneCount) << mnemonic;
      reached.insert(id);
    }
  }
  // Every phone but breath (eSpeak has none) is something eSpeak can say.
  EXPECT_EQ(reached.size(), phonetics::kPhoneCount - 1);
  EXPECT_EQ(reached.count(phonetics::kBreath), 0u);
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

TEST(EspeakPhones, AnEnglishPhonemeOutsideTheTableFallsBackByArticulation) {
  // Russian's long o, as the en-us voice says "Москва"; a French front rounded vowel.
  const auto o = espeak_phones("o:");
  EXPECT_TRUE(o.fallback);
  ASSERT_EQ(o.phones.size(), 1u);
  EXPECT_EQ(phonetics::phone_name(o.phones[0]), "UH");
  const auto y = espeak_phones("y");
  EXPECT_TRUE(y.fallback);
  ASSERT_EQ(y.phones.size(), 1u);
  EXPECT_EQ(phonetics::phone_name(y.phones[0]), "UW");
  // Characters the notation lacks: a guess from the rest, flagged in any language.
  for (const char* language : {"en", "fr"}) {
    const auto guess = espeak_phones("t{", language);
    EXPECT_TRUE(guess.fallback);
    ASSERT_EQ(guess.phones.size(), 1u);
    EXPECT_EQ(phonetics::phone_name(guess.phones[0]), "T");
  }
  EXPECT_FALSE(espeak_phones("", "fr").fallback);
  EXPECT_TRUE(espeak_phones("", "fr").phones.empty());
  EXPECT_EQ(phonetics::phone_name(espeak_phones("{}", "fr").phones[0]), "AH")
      << "nothing understood: the neutral vowel";
}

TEST(EspeakPhones, OtherLanguagesGoByArticulation) {
  const auto in = [](std::string_view language, std::string_view mnemonic) {
    std::vector<std::string_view> out;
    const auto mapped = espeak_phones(mnemonic, language);
    EXPECT_FALSE(mapped.fallback) << language << " " << mnemonic;
    for (const phonetics::PhoneId id : mapped.phones) out.push_back(phonetics::phone_name(id));
    return out;
  };
  EXPECT_THAT(in("fr", "y"), ElementsAre("UW"));  // front rounded: the rounding shows
  EXPECT_THAT(in("pl", "y"), ElementsAre("IY"));  // Polish y is ɨ: spread
  EXPECT_THAT(in("fr", "a"), ElementsAre("AA"));
  EXPECT_THAT(in("es", "e"), ElementsAre("EH"));
  EXPECT_THAT(in("de", "aI"), ElementsAre("AY"));  // a diphthong stays one phone
  EXPECT_THAT(in("de", "aU"), ElementsAre("AW"));
  EXPECT_THAT(in("de", "OY"), ElementsAre("OW"));  // ɔʏ: rounded throughout, as OW's movement
  EXPECT_THAT(in("cmn", "iAu"), ElementsAre("IY", "AW"));
  EXPECT_THAT(in("de", "pF"), ElementsAre("F"));      // an affricate is one sound
  EXPECT_THAT(in("cmn", "ts.h"), ElementsAre("CH"));  // aspirated retroflex affricate
  EXPECT_THAT(in("pl", "tS;"), ElementsAre("S"));     // alveolo-palatal: spread, not rounded
  EXPECT_THAT(in("de", "x"), ElementsAre("K"));
  EXPECT_THAT(in("es", "r"), ElementsAre("R"));
  EXPECT_THAT(in("de", "R"), ElementsAre("R"));    // uvular: still the rhotic
  EXPECT_THAT(in("fr", "r\""), ElementsAre("G"));  // a uvular fricative: the back closure's mouth
  EXPECT_THAT(in("de", "?"), ElementsAre("K"));    // a closure far back
  EXPECT_THAT(in("es", "B"), ElementsAre("V"));    // β: lips near, not closed
  EXPECT_THAT(in("fr", "E~"), ElementsAre("EH"));
  EXPECT_THAT(in("es", "_:"), ElementsAre("SIL"));
  EXPECT_THAT(in("es", "||"), ElementsAre("SIL"));
  EXPECT_TRUE(in("es", ";").empty());
  EXPECT_TRUE(in("cmn", "(en)").empty());
  // English voices keep the English table: "a" is the vowel of "trap" there.
  EXPECT_THAT(in("en-us", "a"), ElementsAre("AE"));
}

TEST(EspeakPhones, EnglishConsonantsGoToTheSpeakersOwnAndItsVowelsStay) {
  // A face whose K opens the mouth as far as an open vowel (a velar stop learnt between open
  // vowels) and whose G does not, and whose IY opens as far as AE.
  phonetics::PhoneArticulations face = phonetics::phone_articulations();
  const auto id = [](std::string_view name) { return phonetics::parse_phone(name); };
  face[id("K")].openness = 1.0;
  face[id("IY")].openness = face[id("AE")].openness;
  const auto all = phonetics::all_phones();
  const auto on_face = [&](std::string_view mnemonic, const std::array<bool, phonetics::kPhoneCount>& available) {
    std::vector<std::string_view> out;
    const auto mapped = espeak_phones(mnemonic, "en-us", available, face);
    EXPECT_FALSE(mapped.fallback) << mnemonic;
    for (const phonetics::PhoneId phone : mapped.phones) out.push_back(phonetics::phone_name(phone));
    return out;
  };
  EXPECT_THAT(on_face("k", all), ElementsAre("G"));  // the velar stop this face shows as one
  EXPECT_THAT(on_face("g", all), ElementsAre("G"));
  EXPECT_THAT(on_face("t", all), ElementsAre("T"));    // measured as the table has it: itself
  EXPECT_THAT(on_face("i:", all), ElementsAre("IY"));  // a vowel keeps the English table's phone
  EXPECT_THAT(on_face("a", all), ElementsAre("AE"));
  EXPECT_THAT(on_face("A@", all), ElementsAre("AA", "R"));
  EXPECT_THAT(on_face("_:", all), ElementsAre("SIL"));
  // A consonant the face was not fitted on goes to its nearest fitted one; an unfitted vowel
  // stays for the model's own backoff.
  auto fitted = all;
  fitted[id("SH")] = fitted[id("ZH")] = fitted[id("ER")] = false;
  EXPECT_THAT(on_face("S", fitted), ElementsAre("CH"));
  EXPECT_THAT(on_face("3:", fitted), ElementsAre("ER"));
  // With the table itself (no speaker's face: `say`, `stream`), the English table as it is.
  EXPECT_THAT(names("k"), ElementsAre("K"));
  EXPECT_THAT(names("S"), ElementsAre("SH"));
}

// docs/PHONES.md's table of other languages' phonemes (scripts/espeak_phonemes.py lists what
// eSpeak's tables hold, and --check finds each in the document): every row's mnemonic maps, in
// each of its voices, to the phones the row gives, and none is a fallback.
TEST(EspeakPhones, TheDocumentedTableOfOtherLanguagesIsTheMapping) {
  std::istringstream doc(read_file(testing::source_dir() / "docs/PHONES.md"));
  std::set<std::string> mnemonics;
  bool inside = false;
  for (std::string line; std::getline(doc, line);) {
    if (line.find("<!-- espeak-phonemes -->") != std::string::npos) inside = !inside;
    if (!inside || !line.starts_with("| `")) continue;
    const auto cells = split(std::string_view(line).substr(1), '|');
    ASSERT_GE(cells.size(), 3u) << line;
    std::string_view cell = trim(cells[0]);
    const std::size_t ticks = cell.starts_with("``") ? 2 : 1;
    const std::string mnemonic(trim(cell.substr(ticks, cell.size() - 2 * ticks)));
    mnemonics.insert(mnemonic);
    for (const auto voice : split_whitespace(cells[1])) {
      const auto mapped = espeak_phones(mnemonic, voice);
      std::string phones;
      for (const phonetics::PhoneId id : mapped.phones) {
        if (!phones.empty()) phones += ' ';
        phones += phonetics::phone_name(id);
      }
      EXPECT_EQ(phones.empty() ? "—" : phones, trim(cells[2])) << voice << " " << mnemonic;
      EXPECT_FALSE(mapped.fallback) << voice << " " << mnemonic;
    }
  }
  EXPECT_FALSE(inside) << "the table's end marker is missing";
  EXPECT_GE(mnemonics.size(), 235u);
}

TEST(EspeakPhones, VoiceLanguages) {
  EXPECT_EQ(voice_language("en-us+f3"), "en-us");
  EXPECT_EQ(voice_language("roa/pt"), "pt");
  EXPECT_EQ(voice_language("FR"), "fr");
  EXPECT_TRUE(is_english("en"));
  EXPECT_TRUE(is_english("en-gb-x-rp"));
  EXPECT_FALSE(is_english("eo"));
  EXPECT_FALSE(is_english("fr"));
}

TEST(EspeakPhones, RepeatedRIsAbsorbed) {
  const phonetics::PhoneId r = phonetics::parse_phone("R"), er = phonetics::parse_phone("ER"),
                           aa = phonetics::parse_phone("AA");
  EXPECT_TRUE(absorbed_after(er, r));
  EXPECT_TRUE(absorbed_after(r, r));
  EXPECT_FALSE(absorbed_after(aa, r));
  EXPECT_FALSE(absorbed_after(r, aa));
}

}  // namespace
}  // namespace lipmotion::synth
