// The global --quiet (docs/CLI.md, "Quiet, verbose and progress"): a command that succeeds with -q
// prints nothing at all, on stdout or stderr, and still writes its outputs. Representative commands
// on the embedded data: face tracking (which prints a summary), MFCC, training (which warns about
// rare phones), cross-validation, and the alignment of a corpus (which prints a summary).
#include <algorithm>

#include <gtest/gtest.h>

#include "support/test_support.hpp"

namespace lipmotion {
namespace {

namespace fs = std::filesystem;
using testing::run_cli;
using testing::sample_dir;
using testing::sample_video;

// Tracks of the embedded sample, tracked with the shipped face model and labelled by phone.
std::vector<std::string> sample_tracks(std::size_t count) {
  std::vector<fs::path> all;
  for (const auto& entry : fs::directory_iterator(sample_dir() / "tracks"))
    if (entry.path().string().ends_with(".track.csv")) all.push_back(entry.path());
  std::sort(all.begin(), all.end());
  all.resize(std::min(count, all.size()));
  return {all.begin(), all.end()};
}

class QuietCommands : public testing::TempDirTest {
 protected:
  // Runs `args` with -q: success, no output of any kind, and every file of `outputs` written.
  void expect_silent_success(std::vector<std::string> args, const std::vector<fs::path>& outputs) {
    args.insert(args.begin(), "-q");
    const auto r = run_cli(args);
    EXPECT_EQ(r.exit_code, 0) << args[1] << ": " << r.err;
    EXPECT_EQ(r.out, "") << args[1];
    EXPECT_EQ(r.err, "") << args[1];
    for (const fs::path& output : outputs) {
      EXPECT_TRUE(fs::is_regular_file(output)) << args[1] << ": " << output;
      EXPECT_GT(fs::file_size(output), 0u) << output;
    }
  }
};

TEST_F(QuietCommands, AamTrackPrintsNoSummary) {
  const std::string model = (testing::shipped_model_file("face.aam")).string();
  // Without -q it says how many frames it tracked (tests/e2e/face_test.cpp checks the line).
  expect_silent_success(
      {"aam", "track", sample_video("bbie9s").string(), "--aam", model, "-o", temp("clip.track.csv").string()},
      {temp("clip.track.csv"), temp("clip.pose.csv")});
}

TEST_F(QuietCommands, MfccTrainAndEvaluatePrintNothing) {
  expect_silent_success({"mfcc", sample_video("bbie9s").string(), "-o", temp("clip.csv").string()}, {temp("clip.csv")});

  // Three short tracks leave most phones with too few frames: train warns about each, unless -q.
  std::vector<std::string> train = {"train", "--model", "dpds"};
  for (const std::string& track : sample_tracks(3)) train.push_back(track);
  train.insert(train.end(), {"-o", temp("dpds.json").string()});
  const auto loud = run_cli(train);
  ASSERT_EQ(loud.exit_code, 0) << loud.err;
  EXPECT_NE(loud.err.find("lipmotion: warning: "), std::string::npos) << "nothing for -q to silence";
  fs::remove(temp("dpds.json"));
  expect_silent_success(train, {temp("dpds.json")});

  std::vector<std::string> evaluate = {"evaluate"};
  for (const std::string& track : sample_tracks(6)) evaluate.push_back(track);
  evaluate.insert(evaluate.end(), {"--models", "hmm", "--folds", "3", "--no-figures", "-o", temp("report").string()});
  expect_silent_success(evaluate, {temp("report") / "report.json", temp("report") / "summary.csv"});
}

TEST_F(QuietCommands, AlignOfACorpusPrintsNothing) {
  // Two clips beside their GRID transcripts. Without -q it says how many it aligned
  // (tests/e2e/align_test.cpp checks the line).
  const fs::path corpus = temp("corpus");
  fs::create_directories(corpus);
  for (const std::string id : {"bbie9s", "bbir7s"}) {
    fs::copy_file(sample_video(id), corpus / (id + ".mpg"));
    fs::copy_file(sample_dir() / "align" / (id + ".align"), corpus / (id + ".align"));
  }
  expect_silent_success({"align", corpus.string(), "-o", temp("aligned").string()},
                        {temp("aligned") / "bbie9s.json", temp("aligned") / "bbir7s.json"});
}

}  // namespace
}  // namespace lipmotion
