// Other languages than English (docs/PHONES.md, "Other languages"): `animate --text --voice L`
// on the embedded speaker for six of eSpeak NG's languages, the warning that the face learnt
// English, and the fallback of an unknown phoneme naming its word.
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <numeric>
#include <set>
#include <sstream>

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "support/test_support.hpp"

namespace lipmotion {
namespace {

using testing::file_contents;
using ::testing::HasSubstr;
using ::testing::Not;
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

// The comma-separated numbers of a CSV row (empty fields are NaN).
std::vector<double> csv_numbers(const std::string& row) {
  std::vector<double> values;
  std::istringstream in(row);
  for (std::string field; std::getline(in, field, ',');) values.push_back(field.empty() ? NAN : std::stod(field));
  return values;
}

// The inner-lip opening (iBUG 62 to 66) over the outer eye-corner distance (36 to 45) of each
// frame of a 23-point *.landmarks.csv: scripts/mouth_energy.py's measure.
std::vector<double> landmark_openings(const std::string& landmarks) {
  std::vector<double> openings;
  for (const std::string& row : lines(landmarks)) {
    if (row.front() < '0' || row.front() > '9') continue;
    const std::vector<double> v = csv_numbers(row);
    const auto point = [&](int i) { return std::pair{v[2 + 2 * i], v[3 + 2 * i]}; };
    const auto distance = [](std::pair<double, double> a, std::pair<double, double> b) {
      return std::hypot(a.first - b.first, a.second - b.second);
    };
    openings.push_back(distance(point(12), point(13)) / distance(point(0), point(3)));
  }
  return openings;
}

// The 16-bit mono samples of a PCM WAV file, and its sample rate.
std::pair<std::vector<std::int16_t>, int> read_wav(const std::string& bytes) {
  std::size_t at = 12;
  int rate = 0;
  while (at + 8 <= bytes.size()) {
    std::uint32_t size = 0;
    std::memcpy(&size, bytes.data() + at + 4, 4);
    const std::string id = bytes.substr(at, 4);
    if (id == "fmt ") std::memcpy(&rate, bytes.data() + at + 12, 4);
    if (id == "data") {
      std::vector<std::int16_t> samples(std::min<std::size_t>(size, bytes.size() - at - 8) / 2);
      std::memcpy(samples.data(), bytes.data() + at + 8, samples.size() * 2);
      return {samples, rate};
    }
    at += 8 + size + (size & 1);
  }
  return {{}, rate};
}

double pearson(const std::vector<double>& x, const std::vector<double>& y) {
  const double n = static_cast<double>(x.size());
  const double mx = std::accumulate(x.begin(), x.end(), 0.0) / n, my = std::accumulate(y.begin(), y.end(), 0.0) / n;
  double sxy = 0, sxx = 0, syy = 0;
  for (std::size_t i = 0; i < x.size(); ++i) {
    sxy += (x[i] - mx) * (y[i] - my);
    sxx += (x[i] - mx) * (x[i] - mx);
    syy += (y[i] - my) * (y[i] - my);
  }
  return sxy / std::sqrt(sxx * syy);
}

class LanguagesTest : public testing::TempDirTest {};

// One sentence of each of the six languages the issue names, by voice.
const std::vector<std::pair<std::string, std::string>> kSentenceOfEachLanguage = {
    {"fr", "Le chat boit du lait sur la table."}, {"de", "Der Junge spielt im Garten mit dem Ball."},
    {"es", "La niña come una manzana roja."},     {"pt", "O pão quente está em cima da mesa."},
    {"it", "Il treno parte alle otto di sera."},  {"pl", "Kot śpi cicho na miękkiej poduszce."},
};

TEST_F(LanguagesTest, SixLanguagesAnimateASentenceEachWithOneWarning) {
  const auto& sentences = kSentenceOfEachLanguage;
  for (const auto& [voice, sentence] : sentences) {
    const auto track = temp(voice + ".track.csv"), alignment = temp(voice + ".json");
    const auto r = run_cli({"animate", "--text", sentence, "--voice", voice, "--track-out", track.string(),
                            "--alignment-out", alignment.string()});
    ASSERT_EQ(r.exit_code, 0) << voice << ": " << r.err;
    // One warning that the face learnt English, and no phoneme of these voices falls back (the
    // model may warn of its own backoffs).
    const auto warnings = lines(r.err);
    EXPECT_EQ(std::count_if(warnings.begin(), warnings.end(),
                            [&](const std::string& w) {
                              return w.find("voice '" + voice + "' is not English") != std::string::npos;
                            }),
              1)
        << voice << ": " << r.err;
    EXPECT_THAT(r.err, Not(HasSubstr("eSpeak NG phoneme"))) << voice;

    const auto json = nlohmann::json::parse(file_contents(alignment));
    const std::size_t words = json["words"].size();
    EXPECT_GE(words, 5u) << voice;
    const auto phones = track_phones(file_contents(track));
    EXPECT_NEAR(static_cast<double>(phones.size()), 25.0 * json["duration"].get<double>(), 1.5) << voice;
    // The frames follow speech: most are not silence, and many phones take their turn (a
    // language's vowels may share the speaker's: Spanish's five take four of his).
    const std::set<std::string> distinct(phones.begin(), phones.end());
    EXPECT_GE(distinct.size(), 9u) << voice;
    EXPECT_GT(std::count_if(phones.begin(), phones.end(), [](const std::string& p) { return p != "SIL"; }),
              static_cast<long>(phones.size() / 2))
        << voice;
  }
}

TEST_F(LanguagesTest, SixLanguagesMouthsFollowTheSound) {
  // kSentenceOfEachLanguage is in neither the measure (scripts/sentences/) nor the development
  // set the mapping was chosen on (scripts/sentences/dev/). docs/PHONES.md, "Does the mouth follow
  // the sound?".
  const auto& sentences = kSentenceOfEachLanguage;
  double sum = 0.0;
  for (const auto& [voice, sentence] : sentences) {
    const auto track = temp(voice + ".track.csv"), audio = temp(voice + ".wav"),
               points = temp(voice + ".landmarks.csv");
    const auto r = run_cli({"-q", "animate", "--text", sentence, "--voice", voice, "--track-out", track.string(),
                            "--audio-out", audio.string(), "--landmarks-out", points.string()});
    ASSERT_EQ(r.exit_code, 0) << voice << ": " << r.err;
    const auto phones = track_phones(file_contents(track));
    const auto openings = landmark_openings(file_contents(points));
    const auto [samples, rate] = read_wav(file_contents(audio));
    ASSERT_EQ(openings.size(), phones.size()) << voice;
    ASSERT_GT(rate, 0) << voice;
    // Over the speech frames: the opening against the log RMS energy of the frame's samples.
    std::vector<double> opening, energy;
    for (std::size_t k = 0; k < phones.size(); ++k) {
      if (phones[k] == "SIL") continue;
      const std::size_t first = k * static_cast<std::size_t>(rate) / 25,
                        last = (k + 1) * static_cast<std::size_t>(rate) / 25;
      double squares = 0.0;
      for (std::size_t i = first; i < std::min(last, samples.size()); ++i) squares += double(samples[i]) * samples[i];
      opening.push_back(openings[k]);
      energy.push_back(20.0 * std::log10(std::sqrt(squares / double(std::max<std::size_t>(last - first, 1))) + 1.0));
    }
    ASSERT_GE(opening.size(), 20u) << voice;
    const double correlation = pearson(opening, energy);
    // One sentence's r varies by about ±0.2 (docs/PHONES.md measures five per language): each
    // must move with the sound, not against it, and together they must follow it.
    EXPECT_GT(correlation, 0.0) << voice << ": the mouth moves against the sound";
    sum += correlation;
  }
  // The articulatory table alone, without the speaker's consonants, stays below this (0.129, a
  // language below 0).
  EXPECT_GT(sum / static_cast<double>(sentences.size()), 0.15);
}

TEST_F(LanguagesTest, TextInAnyLanguageNeedsTheSpeakersFaceModel) {
  // The speaker's consonants (and another language's vowels) are measured on the face model: a
  // missing or broken one is one error line naming it, and nothing is written, in English too.
  testing::write_file(temp("broken.aam"), "LMAAM\r\n\x1a");
  for (const std::string& aam : {temp("missing.aam").string(), temp("broken.aam").string()}) {
    for (const auto& [voice, text] : {std::pair{"fr", "Bonjour."}, std::pair{"en-us", "Hello."}}) {
      const auto track = temp(std::string(voice) + ".track.csv");
      const auto r =
          run_cli({"animate", "--text", text, "--voice", voice, "--aam", aam, "--track-out", track.string()});
      EXPECT_TRUE(testing::is_one_error_line(r, std::filesystem::path(aam).filename().string(), 1))
          << voice << ": " << r.err;
      EXPECT_FALSE(std::filesystem::exists(track)) << voice;
    }
  }
}

TEST_F(LanguagesTest, EnglishTextTakesTheSpeakersVelarStop) {
  // The shipped speaker's K opens his mouth further than any vowel (GRID says it between open
  // vowels), his G little: an English k is his G on the face, its vowels the English table's.
  const auto track = temp("cake.track.csv");
  const auto r = run_cli({"-q", "animate", "--text", "Take a cake.", "--track-out", track.string()});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  std::set<std::string> phones;
  for (const std::string& phone : track_phones(file_contents(track))) phones.insert(phone);
  EXPECT_EQ(phones.count("K"), 0u);
  EXPECT_EQ(phones.count("G"), 1u);
  EXPECT_EQ(phones.count("EY"), 1u);
}

TEST_F(LanguagesTest, QuietSilencesTheWarning) {
  const auto r = run_cli({"-q", "say", "Bonjour tout le monde.", "--voice", "fr", "-o", temp("fr.wav").string()});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_TRUE(r.err.empty()) << r.err;
  EXPECT_TRUE(r.out.empty()) << r.out;
}

TEST_F(LanguagesTest, AForeignPhonemeInAnEnglishVoiceNamesItsWordAndFallsBack) {
  // en-us reads Cyrillic with Russian's phonemes: "o:" is not in the English table.
  const auto r =
      run_cli({"say", "I flew to Москва today.", "-o", temp("m.wav").string(), "--alignment", temp("m.json").string()});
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
  const auto r = run_cli(
      {"say", "Lay green at J three again.", "-o", temp("en.wav").string(), "--alignment", temp("en.json").string()});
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
