// The dynamics models' audio conditioning through the CLI, on the embedded GRID sample: `train
// --audio` learns it from the clips' recordings, `generate --audio`, `animate --audio` and
// `evaluate --audio` use it, `--no-audio-conditioning` leaves it out, and bad recordings are one
// clear error.
#include <fstream>
#include <sstream>

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "support/test_support.hpp"

namespace lipmotion {
namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;
using testing::run_cli;
using testing::sample_dir;
using testing::sample_video;

constexpr const char* kClip = "bbie9s";

nlohmann::json read_json(const fs::path& file) { return nlohmann::json::parse(std::ifstream(file)); }

// The feature rows of a track file (lines that start with a frame number).
std::vector<std::string> rows(const fs::path& file) {
  std::vector<std::string> out;
  std::ifstream in(file);
  for (std::string line; std::getline(in, line);)
    if (!line.empty() && line.front() >= '0' && line.front() <= '9') out.push_back(line);
  return out;
}

class AudioConditioningCli : public testing::TempDirTest {
 protected:
  // One model for the whole suite: the embedded tracks with their recordings.
  static void SetUpTestSuite() {
    model_dir_ = fs::temp_directory_path() / ("lipmotion_audio_conditioning_" + std::to_string(::getpid()));
    fs::create_directories(model_dir_);
    const auto r = run_cli({"-q", "train", "--model", "dpds", (sample_dir() / "tracks").string(), "--audio",
                            (sample_dir() / "video").string(), "-o", model().string()});
    ASSERT_EQ(r.exit_code, 0) << r.err;
  }
  static void TearDownTestSuite() { fs::remove_all(model_dir_); }
  static fs::path model() { return model_dir_ / "dpds.json"; }
  static fs::path track() { return sample_dir() / "tracks" / (std::string(kClip) + ".track.csv"); }

 private:
  static inline fs::path model_dir_;
};

TEST_F(AudioConditioningCli, TrainWithTheRecordingsLearnsIt) {
  const nlohmann::json m = read_json(model());
  EXPECT_EQ(m["version"], 4);
  ASSERT_TRUE(m.contains("audio_conditioning"));
  const auto& a = m["audio_conditioning"];
  EXPECT_EQ(a["features"], "mfcc_e_statics_deltas_per_video_frame");
  EXPECT_EQ(a["audio_features"], 26);
  EXPECT_EQ(a["context"], 4);
  EXPECT_EQ(a["smoothing"], 1);
  EXPECT_EQ(a["weights"].size(), 9u * 26u * 7u + 7u);
  EXPECT_EQ(a["lambdas"].size(), 32u);
  // Without the recordings (or with the flag) the model has none, and its file stays at version 3.
  const auto r = run_cli({"-q", "train", "--model", "dpds", (sample_dir() / "tracks").string(), "--audio",
                          (sample_dir() / "video").string(), "--no-audio-conditioning", "-o",
                          temp("plain.json").string()});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const nlohmann::json plain = read_json(temp("plain.json"));
  EXPECT_EQ(plain["version"], 3);
  EXPECT_FALSE(plain.contains("audio_conditioning"));
}

TEST_F(AudioConditioningCli, GenerateAndAnimateCorrectThePathWithTheSound) {
  const std::string video = sample_video(kClip).string();
  ASSERT_EQ(run_cli({"-q", "generate", "--model", model().string(), "--track", track().string(), "-o",
                     temp("phones.track.csv").string()})
                .exit_code,
            0);
  const auto g = run_cli({"-q", "generate", "--model", model().string(), "--track", track().string(), "--audio", video,
                          "-o", temp("audio.track.csv").string()});
  ASSERT_EQ(g.exit_code, 0) << g.err;
  EXPECT_THAT(testing::file_contents(temp("audio.track.csv")), HasSubstr("audio_conditioned=yes"));
  const auto without = rows(temp("phones.track.csv")), with = rows(temp("audio.track.csv"));
  ASSERT_EQ(with.size(), without.size());
  ASSERT_EQ(with.size(), rows(track()).size());
  std::size_t changed = 0;
  for (std::size_t f = 0; f < with.size(); ++f) changed += with[f] != without[f] ? 1 : 0;
  EXPECT_GT(changed, with.size() / 2);

  // animate: the given alignment, so that only the conditioning differs between the runs.
  const std::string alignment = (sample_dir() / "alignments" / (std::string(kClip) + ".json")).string();
  const auto run_animate = [&](const std::string& out, std::vector<std::string> extra) {
    std::vector<std::string> args = {"-q",       "animate",  "--audio",   video, "--alignment", alignment, "--model",
                                     model().string(), "--track-out", out};
    args.insert(args.end(), extra.begin(), extra.end());
    return run_cli(args);
  };
  ASSERT_EQ(run_animate(temp("a.track.csv").string(), {}).exit_code, 0);
  ASSERT_EQ(run_animate(temp("b.track.csv").string(), {"--no-audio-conditioning"}).exit_code, 0);
  const auto a = rows(temp("a.track.csv")), b = rows(temp("b.track.csv"));
  ASSERT_EQ(a.size(), b.size());
  EXPECT_NE(a, b);
  // To standard output the same rows come, all at the end.
  const auto stdout_run = run_animate("-", {});
  ASSERT_EQ(stdout_run.exit_code, 0) << stdout_run.err;
  std::istringstream lines(stdout_run.out);
  std::vector<std::string> streamed;
  for (std::string line; std::getline(lines, line);)
    if (!line.empty() && line.front() >= '0' && line.front() <= '9') streamed.push_back(line);
  EXPECT_EQ(streamed, a);
  // The flag needs recorded speech.
  EXPECT_TRUE(testing::is_one_error_line(
      run_cli({"animate", "--text", "hello", "--no-audio-conditioning", "--track-out", temp("c.csv").string()}),
      "--audio", 2));
}

TEST_F(AudioConditioningCli, EvaluateLearnsItPerFoldAndSaysSo) {
  // A short context keeps the per-fold fits quick.
  const auto r = run_cli({"-q", "evaluate", (sample_dir() / "tracks").string(), "--models", "dpds", "--folds", "3",
                          "--audio", (sample_dir() / "video").string(), "--audio-context", "1", "--no-figures",
                          "--no-discriminator", "-o", temp("report").string()});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const nlohmann::json report = read_json(temp("report/report.json"));
  EXPECT_TRUE(report["audio_conditioned"].get<bool>());
  EXPECT_EQ(report["fit"]["audio_conditioning"]["context"], 1);
  EXPECT_TRUE(testing::is_one_error_line(
      run_cli({"evaluate", (sample_dir() / "tracks").string(), "--audio", (sample_dir() / "video").string(), "--plain",
               "-o", temp("r2").string()}),
      "--audio", 2));
}

TEST_F(AudioConditioningCli, MissingOrWrongRecordingsAreOneClearError) {
  // A folder with the recordings of some tracks only.
  fs::create_directories(temp("some"));
  fs::copy_file(sample_video(kClip), temp("some") / (std::string(kClip) + ".mpg"));
  auto r = run_cli({"-q", "train", "--model", "hmm", (sample_dir() / "tracks").string(), "--audio",
                    temp("some").string(), "-o", temp("m.json").string()});
  EXPECT_TRUE(testing::is_one_error_line(r, "no recording of the track", 1));
  EXPECT_FALSE(fs::exists(temp("m.json")));
  // A recording that is not one: the track's name on a file of noise.
  fs::create_directories(temp("bad"));
  testing::write_file(temp("bad") / (std::string(kClip) + ".wav"), "not a wav file at all");
  r = run_cli({"-q", "train", "--model", "hmm", track().string(), "--audio", temp("bad").string(), "-o",
               temp("m.json").string()});
  EXPECT_TRUE(testing::is_one_error_line(r, kClip, 1));
  // A recording far shorter than its track.
  std::vector<std::int16_t> tenth(1600, 100);
  fs::create_directories(temp("short"));
  testing::write_wav(temp("short") / (std::string(kClip) + ".wav"), tenth);
  r = run_cli({"-q", "train", "--model", "hmm", track().string(), "--audio", temp("short").string(), "-o",
               temp("m.json").string()});
  EXPECT_TRUE(testing::is_one_error_line(r, "was not made from it", 1));
  EXPECT_TRUE(testing::is_one_error_line(
      run_cli({"train", "--model", "dpds", track().string(), "--audio", temp("none").string(), "-o",
               temp("m.json").string()}),
      "none", 1));
  // generate --audio with --sample is a usage error.
  EXPECT_TRUE(testing::is_one_error_line(run_cli({"generate", "--model", model().string(), "--track", track().string(),
                                                  "--audio", sample_video(kClip).string(), "--sample", "-o",
                                                  temp("s.csv").string()}),
                                         "--sample", 2));
}

}  // namespace
}  // namespace lipmotion
