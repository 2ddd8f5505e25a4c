// Input an attacker or a careless user gives (issue 13): absurd sizes, durations and values,
// devices and endless lines. Each is refused at once with one error line naming the input, and
// nothing is written that lipmotion could not read back (docs/LIMITS.md).
#include <cmath>
#include <random>
#include <sstream>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "support/test_support.hpp"

namespace lipmotion {
namespace {

namespace fs = std::filesystem;
using testing::file_contents;
using ::testing::HasSubstr;
using testing::is_one_error_line;
using testing::run_cli;
using testing::write_file;

const std::vector<std::string> kKinds = {"dpds", "slds", "brand", "hmm", "arhmm"};
const std::vector<std::string> kPhones = {"SIL", "AA", "B", "IY", "M"};

class Abuse : public testing::TempDirTest {
 protected:
  std::string model() const { return testing::shipped_model_file("dpds.json").string(); }
  // Tracks of 2 features driven by a few phones, every value times `scale`.
  void write_tracks(const fs::path& dir, int count, double scale) {
    fs::create_directories(dir);
    std::mt19937_64 rng(3);
    std::normal_distribution<double> noise(0.0, 0.05);
    std::uniform_int_distribution<int> phone(1, static_cast<int>(kPhones.size()) - 1), duration(2, 6);
    for (int i = 0; i < count; ++i) {
      std::ostringstream out;
      out.precision(17);
      out << "# fps=25\nframe,t,phone,y0,y1\n";
      std::vector<int> phones(4, 0);
      while (phones.size() < 50) phones.insert(phones.end(), static_cast<std::size_t>(duration(rng)), phone(rng));
      phones.resize(54, 0);
      for (std::size_t t = 0; t < phones.size(); ++t) {
        out << t << ',' << static_cast<double>(t) / 25.0 << ',' << kPhones[static_cast<std::size_t>(phones[t])];
        for (int k = 0; k < 2; ++k) out << ',' << scale * (std::sin(phones[t] * (k + 1)) + noise(rng));
        out << '\n';
      }
      write_file(dir / ("clip" + std::to_string(i) + ".track.csv"), out.str());
    }
  }
};

TEST_F(Abuse, StreamRefusesALabelBeyondTheMaximumDuration) {
  const auto endless = run_cli({"stream", "--model", model(), "--fps", "25"}, "0 10000000 SIL\n");
  EXPECT_TRUE(is_one_error_line(endless, "stdin line 1: ends at 10000000 s, beyond the 3600 s allowed", 1));
  EXPECT_LT(endless.out.size(), 1000u);  // the header, no frames
  const std::vector<std::string> short_limit{"stream", "--model", model(), "--fps", "25", "--max-duration", "2"};
  EXPECT_TRUE(is_one_error_line(run_cli(short_limit, "0 3 SIL\n"), "--max-duration", 1));
  const auto within = run_cli(short_limit, "0 1.5 SIL\n");
  EXPECT_EQ(within.exit_code, 0) << within.err;
  EXPECT_THAT(within.out, HasSubstr("\n36,1.440000,SIL,"));
  EXPECT_TRUE(is_one_error_line(run_cli({"stream", "--model", model(), "--fps", "25", "--max-duration", "-1"}, ""),
                                "--max-duration must be a positive number", 2));
}

TEST_F(Abuse, StreamRefusesAnEndlessLine) {
  const auto result = run_cli({"stream", "--model", model(), "--fps", "25"}, std::string(20000, '0'));
  EXPECT_TRUE(is_one_error_line(result, "stdin: a line longer than 4096 bytes", 1));
}

TEST_F(Abuse, GenerateRefusesLabelsThatLastMonths) {
  // 115 days, in HTK's 100 ns units: within any label file's times, beyond what is generated.
  write_file(temp("months.lab"), "0 99360000000000 SIL\n");
  const std::string out = temp("out.track.csv").string();
  EXPECT_TRUE(is_one_error_line(
      run_cli({"generate", "--model", model(), "--labels", temp("months.lab").string(), "--fps", "25", "-o", out}),
      "months.lab: lasts 9936000 s, more than the 3600 s allowed (--max-duration raises the limit)", 1));
  EXPECT_FALSE(fs::exists(out));
}

// A text whose speech lasts about a minute: far past a --max-duration of 2 s.
std::string minute_of_text() {
  std::string text;
  for (int i = 0; i < 30; ++i) text += "Place green with nine again, lay red at g nine soon. ";
  return text;
}

TEST_F(Abuse, SayStopsASpeechBeyondTheMaximumDuration) {
  write_file(temp("long.txt"), minute_of_text());
  const std::string wav = temp("o.wav").string(), alignment = temp("o.json").string();
  const auto from_file = run_cli(
      {"say", "--text-file", temp("long.txt").string(), "-o", wav, "--alignment", alignment, "--max-duration", "2"});
  EXPECT_TRUE(is_one_error_line(
      from_file, "long.txt: its speech lasts longer than the 2 s allowed (--max-duration raises the limit)", 1));
  EXPECT_FALSE(fs::exists(wav));
  EXPECT_FALSE(fs::exists(alignment));
  EXPECT_TRUE(is_one_error_line(run_cli({"say", minute_of_text(), "-o", wav, "--max-duration", "2"}),
                                "the text: its speech lasts longer than the 2 s allowed", 1));
  EXPECT_TRUE(is_one_error_line(run_cli({"say", "hello", "-o", wav, "--max-duration", "0"}),
                                "--max-duration must be a positive number", 2));
  const auto within = run_cli({"say", "Bin blue at F two now.", "-o", wav, "--max-duration", "5"});
  EXPECT_EQ(within.exit_code, 0) << within.err;
  EXPECT_TRUE(fs::exists(wav));
}

TEST_F(Abuse, AnimateStopsASpeechOrRecordingBeyondTheMaximumDuration) {
  const std::string track = temp("o.track.csv").string();
  EXPECT_TRUE(
      is_one_error_line(run_cli({"animate", "--text", minute_of_text(), "--track-out", track, "--max-duration", "2"}),
                        "the text: its speech lasts longer than the 2 s allowed", 1));
  EXPECT_FALSE(fs::exists(track));
  // A GRID clip lasts 3 s.
  const fs::path clip = testing::sample_video("bbie9s");
  const auto recorded = run_cli({"animate", "--audio", clip.string(), "--alignment",
                                 (testing::sample_dir() / "alignments" / "bbie9s.json").string(), "--track-out", track,
                                 "--max-duration", "1"});
  EXPECT_TRUE(is_one_error_line(recorded, clip.filename().string() + ": lasts 3 s, more than the 1 s allowed", 1));
  EXPECT_FALSE(fs::exists(track));
  EXPECT_TRUE(is_one_error_line(run_cli({"animate", "--text", "hello", "--track-out", track, "--max-duration", "-3"}),
                                "--max-duration must be a positive number", 2));
}

TEST_F(Abuse, RenderStopsATrackBeyondTheMaximumDuration) {
  const fs::path track = testing::sample_dir() / "tracks" / "bbie9s.track.csv";  // 3 s
  const std::string video = temp("o.mp4").string();
  EXPECT_TRUE(
      is_one_error_line(run_cli({"aam", "render", track.string(), "-o", video, "--max-duration", "1"}),
                        "bbie9s.track.csv: lasts 3 s, more than the 1 s allowed (--max-duration raises the limit)", 1));
  EXPECT_FALSE(fs::exists(video));
  EXPECT_TRUE(is_one_error_line(run_cli({"aam", "render", track.string(), "-o", video, "--max-duration", "nan"}),
                                "--max-duration must be a positive number", 2));
  EXPECT_FALSE(fs::exists(video));
}

TEST_F(Abuse, DevicesAreRefusedNotReadForever) {
  const std::string out = temp("out.track.csv").string();
  EXPECT_TRUE(is_one_error_line(run_cli({"generate", "--model", model(), "--track", "/dev/zero", "-o", out}),
                                "/dev/zero: is a device, expected a file", 1));
  EXPECT_TRUE(is_one_error_line(
      run_cli({"generate", "--model", "/dev/zero", "--labels", temp("x.lab").string(), "--fps", "25", "-o", out}),
      "/dev/zero: is a device", 1));
}

TEST_F(Abuse, FrameRatesOutsideTheSaneRangeAreUsageErrors) {
  write_file(temp("short.lab"), "0 3000000 SIL\n");
  for (const char* fps : {"1e-10", "0.5", "1001", "1/1000000000"}) {
    const auto result = run_cli({"generate", "--model", model(), "--labels", temp("short.lab").string(), "--fps", fps,
                                 "-o", temp("o.track.csv").string()});
    EXPECT_TRUE(is_one_error_line(result, "from 1 to 1000 frames a second", 2)) << fps;
  }
  EXPECT_TRUE(is_one_error_line(run_cli({"stream", "--model", model(), "--fps", "1e-10"}, "0 1 SIL\n"),
                                "invalid frame rate '1e-10'", 2));
}

TEST_F(Abuse, TrainRefusesOverflowingValuesForEveryKind) {
  write_tracks(temp("tracks"), 6, 1.0);
  std::string text = file_contents(temp("tracks/clip2.track.csv"));
  const std::size_t row = text.find("\n7,");
  const std::size_t last_comma = text.find('\n', row + 1);
  text.replace(text.rfind(',', last_comma) + 1, last_comma - text.rfind(',', last_comma) - 1, "1e155");
  write_file(temp("tracks/clip2.track.csv"), text);
  for (const std::string& kind : kKinds) {
    const std::string out = temp(kind + ".json").string();
    EXPECT_TRUE(is_one_error_line(run_cli({"train", "--model", kind, temp("tracks").string(), "-o", out}),
                                  "clip2.track.csv: line 10: y1 = 1e155 is beyond any face feature", 1))
        << kind;
    EXPECT_FALSE(fs::exists(out)) << kind;
  }
}

TEST_F(Abuse, ModelsTrainedOnTheLargestValuesLoadAgain) {
  // Values near the tracks' bound: every kind trains a model that generate reads back.
  write_tracks(temp("tracks"), 6, 5e8);
  write_file(temp("short.lab"), "0 3000000 SIL\n3000000 6000000 AA\n6000000 9000000 SIL\n");
  for (const std::string& kind : kKinds) {
    const std::string model = temp(kind + ".json").string();
    const auto trained = run_cli({"train", "--model", kind, temp("tracks").string(), "-o", model});
    ASSERT_EQ(trained.exit_code, 0) << kind << ": " << trained.err;
    const auto generated = run_cli({"generate", "--model", model, "--labels", temp("short.lab").string(), "--fps", "25",
                                    "-o", temp(kind + ".track.csv").string()});
    EXPECT_EQ(generated.exit_code, 0) << kind << ": " << generated.err;
  }
}

TEST_F(Abuse, AHugeInputLineIsCutInTheMessage) {
  write_file(temp("long.track.csv"), "# fps=25\nframe,t,phone,y0\n0,0," + std::string(1 << 20, 'Q') + ",1\n");
  const auto result = run_cli(
      {"generate", "--model", model(), "--track", temp("long.track.csv").string(), "-o", temp("o.track.csv").string()});
  EXPECT_TRUE(is_one_error_line(result, "long.track.csv: line 3: unknown phone label 'QQQ", 1));
  EXPECT_LT(result.err.size(), 600u);
  EXPECT_THAT(result.err, HasSubstr("Q\xE2\x80\xA6'"));
}

TEST_F(Abuse, ALongVoiceNameIsRefusedNotPassedToEspeak) {
  const std::string voice = "en-" + std::string(40, 'x');
  EXPECT_TRUE(is_one_error_line(run_cli({"say", "hello", "--voice", voice, "-o", temp("o.wav").string()}),
                                "eSpeak NG voice 'en-xxxx", 1));
  EXPECT_TRUE(is_one_error_line(
      run_cli({"say", "hello", "--voice", "en-us+" + std::string(40, 'f'), "-o", temp("o.wav").string()}), "not found",
      1));
  const auto listed = run_cli({"say", "hello", "--voice", "en-us+f3", "-o", temp("o.wav").string()});
  EXPECT_EQ(listed.exit_code, 0) << listed.err;
}

}  // namespace
}  // namespace lipmotion
