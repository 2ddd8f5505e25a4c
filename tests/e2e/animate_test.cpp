// `lipmotion animate`: text to speech to face parameters to video with sound, in one command;
// and how it fails. The dynamics model is trained here on a tracked embedded clip (its phone
// column relabelled, since the GRID sample has no phone-level alignment): the test checks the
// pipeline's timing and consistency, not the model's quality.
#include <algorithm>
#include <fstream>
#include <sstream>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "support/test_support.hpp"

namespace lipmotion {
namespace {

namespace fs = std::filesystem;
using testing::file_contents;
using ::testing::HasSubstr;
using testing::run_cli;

std::vector<std::string> data_rows(const fs::path& file) {
  std::vector<std::string> rows;
  std::istringstream in(file_contents(file));
  for (std::string line; std::getline(in, line);)
    if (!line.empty() && line.front() >= '0' && line.front() <= '9') rows.push_back(line);
  return rows;
}

std::string field(const std::string& row, std::size_t index) {
  std::size_t begin = 0;
  for (std::size_t i = 0; i < index; ++i) begin = row.find(',', begin) + 1;
  return row.substr(begin, row.find(',', begin) - begin);
}

class AnimateCommandTest : public testing::TempDirTest {
 protected:
  static void SetUpTestSuite() {
    dir_ = fs::temp_directory_path() / ("lipmotion_animate_" + std::to_string(::getpid()));
    fs::create_directories(dir_);
    const auto tracked = run_cli({"aam", "track", testing::sample_video("bbie9s").string(), "--aam",
                                  "models/grid_s1/face.aam", "-o", (dir_ / "clip.track.csv").string()});
    ASSERT_EQ(tracked.exit_code, 0) << tracked.err;
    // Every frame labelled, eight phones in turn, three frames each.
    const char* phones[] = {"SIL", "B", "IH", "N", "L", "UW", "AE", "T"};
    std::istringstream in(file_contents(dir_ / "clip.track.csv"));
    std::ofstream out(dir_ / "labelled.track.csv");
    for (std::string line; std::getline(in, line);) {
      if (!line.empty() && line.front() >= '0' && line.front() <= '9') {
        const std::size_t frame = std::stoul(field(line, 0));
        const std::size_t a = line.find(',', line.find(',') + 1) + 1;
        line = line.substr(0, a) + phones[(frame / 3) % 8] + line.substr(line.find(',', a));
      }
      out << line << '\n';
    }
    out.close();
    const auto trained =
        run_cli({"train", "--model", "hmm", (dir_ / "labelled.track.csv").string(), "-o", model().string()});
    ASSERT_EQ(trained.exit_code, 0) << trained.err;
  }
  static void TearDownTestSuite() { fs::remove_all(dir_); }
  static fs::path model() { return dir_ / "hmm.json"; }

  // One error line naming `part`, exit `code`, nothing left behind.
  void expect_failure(std::vector<std::string> args, int code, const std::string& part) {
    const auto before = testing::list_files(temp_dir());
    EXPECT_TRUE(testing::is_one_error_line(run_cli(args), part, code));
    EXPECT_EQ(testing::list_files(temp_dir()), before) << "left files behind";
  }

 private:
  static fs::path dir_;
};
fs::path AnimateCommandTest::dir_;

TEST_F(AnimateCommandTest, TextBecomesAVideoWithSoundAndATrackThatFollowsTheAlignment) {
  const auto r = run_cli({"animate", "--text", "Bin blue at F two now.", "--model", model().string(), "-o",
                          temp("bin.mp4").string(), "--track-out", temp("bin.track.csv").string(), "--alignment-out",
                          temp("bin.json").string(), "--audio-out", temp("bin.wav").string(), "--quiet"});
  ASSERT_EQ(r.exit_code, 0) << r.err;

  // The track's phone column is the alignment voted into frames, one row for each 40 ms frame
  // that starts within the speech.
  const auto voted =
      run_cli({"labels", temp("bin.json").string(), "--fps", "25", "-o", temp("voted.track.csv").string()});
  ASSERT_EQ(voted.exit_code, 0) << voted.err;
  const auto track = data_rows(temp("bin.track.csv"));
  const auto expected = data_rows(temp("voted.track.csv"));
  ASSERT_GT(track.size(), 25u);
  ASSERT_EQ(track.size(), expected.size());
  for (std::size_t f = 0; f < track.size(); ++f) {
    EXPECT_EQ(field(track[f], 0), std::to_string(f));
    EXPECT_EQ(field(track[f], 2), field(expected[f], 2)) << "frame " << f;
    EXPECT_FALSE(field(track[f], 3 + 31).empty());  // 32 face parameters
  }
  EXPECT_THAT(file_contents(temp("bin.track.csv")), HasSubstr("# fps=25\n"));

  // The video's sound is the speech: its MFCC frames (10 ms) span the WAV's length.
  const auto wav_mfcc = run_cli({"mfcc", temp("bin.wav").string(), "-o", temp("wav.csv").string()});
  const auto mp4_mfcc = run_cli({"mfcc", temp("bin.mp4").string(), "-o", temp("mp4.csv").string()});
  ASSERT_EQ(wav_mfcc.exit_code, 0) << wav_mfcc.err;
  ASSERT_EQ(mp4_mfcc.exit_code, 0) << mp4_mfcc.err;
  const double wav_frames = static_cast<double>(data_rows(temp("wav.csv")).size());
  EXPECT_NEAR(static_cast<double>(data_rows(temp("mp4.csv")).size()), wav_frames, 6.0);  // AAC priming and padding
  EXPECT_NEAR(wav_frames / 100.0, static_cast<double>(track.size()) / 25.0, 0.05);
}

TEST_F(AnimateCommandTest, OtherFrameRatesAndTextFiles) {
  { std::ofstream(temp("line.txt")) << "Place red with G nine soon."; }
  const auto r = run_cli({"animate", "--text-file", temp("line.txt").string(), "--model", model().string(), "--fps",
                          "30000/1001", "--track-out", temp("line.track.csv").string(), "--alignment-out",
                          temp("line.json").string(), "--quiet"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto voted =
      run_cli({"labels", temp("line.json").string(), "--fps", "30000/1001", "-o", temp("voted.track.csv").string()});
  ASSERT_EQ(voted.exit_code, 0) << voted.err;
  EXPECT_EQ(data_rows(temp("line.track.csv")).size(), data_rows(temp("voted.track.csv")).size());
  EXPECT_THAT(file_contents(temp("line.track.csv")), HasSubstr("# fps=30000/1001\n"));
}

TEST_F(AnimateCommandTest, TrackToStandardOutput) {
  const auto r = run_cli({"animate", "--text", "Set white by A four please.", "--model", model().string(),
                          "--track-out", "-", "--alignment-out", temp("set.json").string(), "--quiet"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(r.out.rfind("# fps=25\n", 0), 0u);
  { std::ofstream(temp("stdout.track.csv")) << r.out; }
  const auto voted =
      run_cli({"labels", temp("set.json").string(), "--fps", "25", "-o", temp("voted.track.csv").string()});
  ASSERT_EQ(voted.exit_code, 0) << voted.err;
  const auto rows = data_rows(temp("stdout.track.csv"));
  const auto expected = data_rows(temp("voted.track.csv"));
  ASSERT_EQ(rows.size(), expected.size());
  for (std::size_t f = 0; f < rows.size(); ++f) EXPECT_EQ(field(rows[f], 2), field(expected[f], 2)) << f;
}

TEST_F(AnimateCommandTest, BadInputsFailWithOneLineAndLeaveNothing) {
  const std::string m = model().string();
  const std::string track = temp("out.track.csv").string();
  expect_failure({"animate", "--text", "hello", "--model", m}, 2, "no output");
  expect_failure({"animate", "--model", m, "--track-out", track}, 2, "no text");
  expect_failure({"animate", "--text", "  ", "--model", m, "--track-out", track}, 2, "no text");
  expect_failure({"animate", "--text", "hello", "--model", m, "--track-out", track, "--fps", "0"}, 2, "frame rate '0'");
  expect_failure({"animate", "--text", "hello", "--model", m, "--track-out", track, "--rate", "9000"}, 2,
                 "--rate 9000");
  expect_failure({"animate", "--text", "hello", "--model", m, "--track-out", temp("out.csv").string()}, 2, "out.csv");
  expect_failure({"animate", "--text", "hello", "--model", m, "--track-out", track, "--alignment-out", track}, 2,
                 "out.track.csv");
  expect_failure({"animate", "--text", "hello", "--model", m, "--track-out", m}, 2, "hmm.json");
  expect_failure({"animate", "--text", "hello", "--model", temp("missing.json").string(), "--track-out", track}, 1,
                 "missing.json");
  { std::ofstream(temp("bad.json")) << "{\"format\": 1"; }
  expect_failure({"animate", "--text", "hello", "--model", temp("bad.json").string(), "--track-out", track}, 1,
                 "bad.json");
  expect_failure({"animate", "--text", "hello", "--model", m, "-o", temp("out.mp4").string(), "--aam",
                  temp("missing.aam").string()},
                 1, "missing.aam");
  expect_failure({"animate", "--text", "...", "--model", m, "--track-out", track}, 1, "no words");
  // A folder that cannot hold files (it is a file), even for root.
  expect_failure({"animate", "--text", "hello", "--model", m, "--track-out", temp("bad.json/out.track.csv").string()},
                 1, "out.track.csv");
  expect_failure(
      {"animate", "--text", "hello", "--model", m, "--track-out", track, "-o", temp("bad.json/out.mp4").string()}, 1,
      "out.mp4");
}

}  // namespace
}  // namespace lipmotion
