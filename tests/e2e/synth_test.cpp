// `lipmotion say`: eSpeak NG speaks text into a WAV file and its alignment; and how it fails.
#include <algorithm>
#include <cstdlib>
#include <fstream>

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "support/test_support.hpp"

namespace lipmotion {
namespace {

namespace fs = std::filesystem;
using ::testing::ElementsAre;
using testing::file_contents;
using ::testing::HasSubstr;
using testing::run_cli;

std::uint32_t u32_at(const std::string& s, std::size_t at) {
  std::uint32_t v = 0;
  for (int i = 3; i >= 0; --i) v = v << 8 | static_cast<unsigned char>(s[at + static_cast<std::size_t>(i)]);
  return v;
}

// Seconds of 16-bit mono audio in a canonical WAV file.
double wav_duration(const fs::path& file) {
  const std::string bytes = file_contents(file);
  EXPECT_GE(bytes.size(), 44u);
  EXPECT_EQ(bytes.substr(0, 4), "RIFF");
  EXPECT_EQ(bytes.substr(36, 4), "data");
  EXPECT_EQ(u32_at(bytes, 40) + 44u, bytes.size());
  return static_cast<double>(u32_at(bytes, 40)) / 2.0 / u32_at(bytes, 24);
}

class SayCommandTest : public testing::TempDirTest {
 protected:
  // The command fails with one error line naming `part`, exit `code`, and leaves nothing behind.
  void expect_failure(const std::vector<std::string>& args, int code, const std::string& part) {
    const auto before = testing::list_files(temp_dir());
    EXPECT_TRUE(testing::is_one_error_line(run_cli(args), part, code));
    EXPECT_EQ(testing::list_files(temp_dir()), before) << "left files behind";
  }
};

TEST_F(SayCommandTest, WritesSpeechAndAnAlignmentThatCoversIt) {
  const auto r = run_cli(
      {"say", "Bin blue at F two now.", "-o", temp("bin.wav").string(), "--alignment", temp("bin.json").string()});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_TRUE(r.out.empty());
  const double seconds = wav_duration(temp("bin.wav"));
  EXPECT_GT(seconds, 1.0);
  EXPECT_LT(seconds, 3.0);

  const auto json = nlohmann::json::parse(file_contents(temp("bin.json")));
  EXPECT_EQ(json["audio"], "bin.wav");
  EXPECT_NEAR(json["duration"].get<double>(), seconds, 1e-6);
  const auto& phones = json["phones"];
  ASSERT_GT(phones.size(), 10u);
  EXPECT_EQ(phones.front()["start"].get<double>(), 0.0);
  EXPECT_NEAR(phones.back()["end"].get<double>(), seconds, 1e-6);
  for (std::size_t i = 1; i < phones.size(); ++i)
    EXPECT_EQ(phones[i]["start"].get<double>(), phones[i - 1]["end"].get<double>()) << "gap before phone " << i;
  std::vector<std::string> words;
  double last_end = 0.0;
  for (const auto& w : json["words"]) {
    words.push_back(w["word"]);
    EXPECT_GE(w["start"].get<double>(), last_end);
    last_end = w["end"].get<double>();
  }
  EXPECT_THAT(words, ElementsAre("bin", "blue", "at", "f", "two", "now"));
  std::string first_word;
  for (const auto& p : json["words"][0]["phones"]) first_word += p["phone"].get<std::string>() + " ";
  EXPECT_EQ(first_word, "B IH N ");
}

TEST_F(SayCommandTest, TextFromAFileAndEveryAlignmentFormat) {
  { std::ofstream(temp("line.txt")) << "Place red with G nine soon.\n"; }
  for (const std::string ext : {".lab", ".TextGrid"}) {
    const auto r = run_cli({"say", "--text-file", temp("line.txt").string(), "-o", temp("line.wav").string(),
                            "--alignment", temp("line" + ext).string(), "--rate", "220", "--voice", "en-gb"});
    ASSERT_EQ(r.exit_code, 0) << r.err;
    EXPECT_GT(fs::file_size(temp("line" + ext)), 100u);
  }
  // The .lab's last phone ends with the audio (100 ns units).
  const std::string lab = file_contents(temp("line.lab"));
  const auto last_line = lab.substr(lab.rfind('\n', lab.size() - 2) + 1);
  const double end = std::stod(last_line.substr(last_line.find(' ') + 1)) * 1e-7;
  EXPECT_NEAR(end, wav_duration(temp("line.wav")), 1e-6);
  EXPECT_THAT(file_contents(temp("line.TextGrid")), HasSubstr("\"nine\""));
}

TEST_F(SayCommandTest, BadInputsFailWithOneLineAndLeaveNothing) {
  const std::string wav = temp("out.wav").string();
  expect_failure({"say", "", "-o", wav}, 2, "no text");
  expect_failure({"say", "  \n ", "-o", wav}, 2, "no text");
  expect_failure({"say", "hello", "-o", wav, "--rate", "5"}, 2, "--rate 5");
  expect_failure({"say", "hello", "-o", wav, "--rate", "100000"}, 2, "--rate 100000");
  expect_failure({"say", "hello", "-o", temp("out.mp3").string()}, 2, "out.mp3");
  expect_failure({"say", "hello", "-o", wav, "--alignment", wav}, 2, "out.wav");
  expect_failure({"say", "hello", "-o", wav, "--alignment", temp("out.txt").string()}, 2, "out.txt");
  expect_failure({"say", "hello", "-o", wav, "--voice", "en-nowhere"}, 1, "en-nowhere");
  expect_failure({"say", "...", "-o", wav}, 1, "no words");
  { std::ofstream(temp("in.wav")) << "hello\n"; }
  expect_failure({"say", "--text-file", temp("in.wav").string(), "-o", temp("in.wav").string()}, 2, "in.wav");
  expect_failure({"say", "--text-file", temp("missing.txt").string(), "-o", wav}, 1, "missing.txt");
  // A folder that cannot hold files (it is a file), even for root.
  expect_failure({"say", "hello", "-o", temp("in.wav/out.wav").string()}, 1, "out.wav");
  expect_failure({"say", "hello", "-o", wav, "--alignment", temp("in.wav/out.json").string()}, 1, "out.json");
}

TEST_F(SayCommandTest, MissingEspeakDataIsOneClearLine) {
  fs::create_directory(temp("nodata"));
  ::setenv("ESPEAK_DATA_PATH", temp("nodata").c_str(), 1);
  const auto r = run_cli({"say", "hello", "-o", temp("hello.wav").string()});
  ::unsetenv("ESPEAK_DATA_PATH");
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
  EXPECT_THAT(r.err, HasSubstr("espeak-ng-data"));
  EXPECT_FALSE(fs::exists(temp("hello.wav")));
}

}  // namespace
}  // namespace lipmotion
