// Other languages than English (docs/PHONES.md, "Other languages"): `animate --text --voice L`
// on the embedded speaker for six of eSpeak NG's languages, the warning that the face learnt
// English, and the fallback of an unknown phoneme naming its word.
#include <algorithm>
#include <set>
#include <sstream>

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "support/test_support.hpp"

namespace lipmotion {
namespace {

using ::testing::HasSubstr;
using ::testing::Not;
using testing::file_contents;
using testing::run_cli;

std::vector<std::string> lines(const std::string& text) {
  std::vector<std::string> out;
  std::istringstream in(text);
  for (std::string line; std::getline(in, line);)
    if (!line.empty()) out.push_back(line);
  return out;
}

// The phone column of a track's frames.
std::vector<std::string> track_phones(const std::string& track) {
  std::vector<std::string> phones;
  for (const std::string& row : lines(track)) {
    if (row.front() < '0' || row.front() > '9') continue;
    const std::size_t a = row.find(',', row.find(',') + 1) + 1;
    phones.push_back(row.substr(a, row.find(',', a) - a));
  }
  return phones;
}

class LanguagesTest : public testing::TempDirTest {};

TEST_F(LanguagesTest, SixLanguagesAnimateASentenceEachWithOneWarning) {
  const std::vector<std::pair<std::string, std::string>> sentences = {
      {"fr", "Le chat boit du lait sur la table."},
      {"de", "Der Junge spielt im Garten mit dem Ball."},
      {"es", "La niña come una manzana roja."},
      {"pt", "O pão quente está em cima da mesa."},
      {"it", "Il treno parte alle otto di sera."},
      {"pl", "Kot śpi cicho na miękkiej poduszce."},
  };
  for (const auto& [voice, sentence] : sentences) {
    const auto track = temp(voice + ".track.csv"), alignment = temp(voice + ".json");
    const auto r = run_cli({"animate", "--text", sentence, "--voice", voice, "--track-out", track.string(),
                            "--alignment-out", alignment.string()});
    ASSERT_EQ(r.exit_code, 0) << voice << ": " << r.err;
    // One warning that the face learnt English, and no phoneme of these voices falls back (the
    // model may warn of its own backoffs).
    const auto warnings = lines(r.err);
    EXPECT_EQ(std::count_if(warnings.begin(), warnings.end(),
                            [&](const std::string& w) { return w.find("voice '" + voice + "' is not English") != std::string::npos; }),
              1)
        << voice << ": " << r.err;
    EXPECT_THAT(r.err, Not(HasSubstr("eSpeak NG phoneme"))) << voice;

    const auto json = nlohmann::json::parse(file_contents(alignment));
    const std::size_t words = json["words"].size();
    EXPECT_GE(words, 5u) << voice;
    const auto phones = track_phones(file_contents(track));
    EXPECT_NEAR(static_cast<double>(phones.size()), 25.0 * json["duration"].get<double>(), 1.5) << voice;
    // The frames follow speech: most are not silence, and many phones take their turn.
    const std::set<std::string> distinct(phones.begin(), phones.end());
    EXPECT_GE(distinct.size(), 10u) << voice;
    EXPECT_GT(std::count_if(phones.begin(), phones.end(), [](const std::string& p) { return p != "SIL"; }),
              static_cast<long>(phones.size() / 2))
        << voice;
  }
}

TEST_F(LanguagesTest, QuietSilencesTheWarning) {
  const auto r = run_cli({"-q", "say", "Bonjour tout le monde.", "--voice", "fr", "-o", temp("fr.wav").string()});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_TRUE(r.err.empty()) << r.err;
  EXPECT_TRUE(r.out.empty()) << r.out;
}

TEST_F(LanguagesTest, AForeignPhonemeInAnEnglishVoiceNamesItsWordAndFallsBack) {
  // en-us reads Cyrillic with Russian's phonemes: "o:" is not in the English table.
  const auto r = run_cli({"say", "I flew to Москва today.", "-o", temp("m.wav").string(), "--alignment",
                          temp("m.json").string()});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_THAT(r.err, HasSubstr("'o:' in 'Москва'"));
  EXPECT_THAT(r.err, HasSubstr("nearest by articulation"));
  EXPECT_THAT(r.err, Not(HasSubstr("is not English")));  // the voice is English
  const auto json = nlohmann::json::parse(file_contents(temp("m.json")));
  std::vector<std::string> words;
  for (const auto& w : json["words"]) words.push_back(w["word"]);
  EXPECT_THAT(words, ::testing::Contains("Москва"));
}

TEST_F(LanguagesTest, EnglishIsUnchanged) {
  // No warning, and the phones of the English table (tests/e2e/synth_test.cpp checks more).
  const auto r = run_cli({"say", "Lay green at J three again.", "-o", temp("en.wav").string(), "--alignment",
                          temp("en.json").string()});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_TRUE(r.err.empty()) << r.err;
  std::string phones;
  const auto json = nlohmann::json::parse(file_contents(temp("en.json")));
  for (const auto& w : json["words"])
    for (const auto& p : w["phones"]) phones += p["phone"].get<std::string>() + " ";
  EXPECT_EQ(phones, "L EY G R IY N AE T JH EY TH R IY AH G EH N ");
}

}  // namespace
}  // namespace lipmotion
