// `lipmotion aam blinks`: the blinks of a few embedded clips learnt into a blinks file; and how it
// fails.
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "support/test_support.hpp"

namespace lipmotion {
namespace {

namespace fs = std::filesystem;
using testing::run_cli;

class AamBlinksCommandTest : public testing::TempDirTest {};

TEST_F(AamBlinksCommandTest, LearnsTheBlinksOfEmbeddedClips) {
  std::vector<std::string> args{
      "aam", "blinks", "--aam", testing::shipped_model_file("face.aam").string(), "-o", temp("blinks.json").string()};
  for (const char* id : {"bbir7s", "lbbk6p", "lwir2n"}) args.push_back(testing::sample_video(id).string());
  const auto r = run_cli(args);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("blinks in 3 clips (225 frames)"), std::string::npos) << r.out;
  const std::string json = testing::file_contents(temp("blinks.json"));
  EXPECT_NE(json.find("\"format\": \"lipmotion-blinks\""), std::string::npos);
  EXPECT_NE(json.find("\"rgba\""), std::string::npos);
}

// Each clip is read at its own frame rate: the same frames played twice as fast (losslessly
// re-encoded at 50 fps) are the same blinks in half the time.
TEST_F(AamBlinksCommandTest, ReadsEachClipAtItsOwnFrameRate) {
  const std::string aam = testing::shipped_model_file("face.aam").string();
  std::vector<std::string> at_25{"aam", "blinks", "--aam", aam, "-o", temp("25.json").string()};
  std::vector<std::string> at_50{"aam", "blinks", "--aam", aam, "-o", temp("50.json").string()};
  for (const char* id : {"bbir7s", "lbbk6p", "lwir2n"}) {
    const fs::path fast = temp(std::string(id) + ".mkv");
    const auto made = testing::run_program({"/usr/bin/ffmpeg", "-nostdin", "-loglevel", "error", "-y", "-i",
                                            testing::sample_video(id).string(), "-an", "-vf", "setpts=0.5*PTS", "-r",
                                            "50", "-c:v", "libx264", "-qp", "0", fast.string()});
    ASSERT_EQ(made.exit_code, 0) << made.err;
    at_25.push_back(testing::sample_video(id).string());
    at_50.push_back(fast.string());
  }
  ASSERT_EQ(run_cli(at_25).exit_code, 0);
  const auto r = run_cli(at_50);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const nlohmann::json slow = nlohmann::json::parse(testing::file_contents(temp("25.json")));
  const nlohmann::json fast = nlohmann::json::parse(testing::file_contents(temp("50.json")));
  EXPECT_EQ(slow["fps"], "25");
  EXPECT_EQ(fast["fps"], "50");
  EXPECT_EQ(fast["frames"], slow["frames"]);
  EXPECT_EQ(fast["blinks"], slow["blinks"]);
  EXPECT_NEAR(fast["rate_per_minute"].get<double>(), 2 * slow["rate_per_minute"].get<double>(), 1e-6);
  EXPECT_NEAR(fast["duration_seconds"]["mean"].get<double>(), slow["duration_seconds"]["mean"].get<double>() / 2, 1e-6);
  EXPECT_TRUE(testing::is_one_error_line(run_cli({"aam", "blinks", testing::sample_video("bbir7s").string(), "--aam",
                                                  aam, "-o", temp("x.json").string(), "--fps", "25"}),
                                         "--fps", 2))
      << "the option is gone: the media says";
}

TEST_F(AamBlinksCommandTest, BadInputsFailWithOneLineAndLeaveNothing) {
  const std::string aam = testing::shipped_model_file("face.aam").string();
  const std::string out = temp("blinks.json").string();
  // One clip with one blink is too few to learn from.
  EXPECT_TRUE(testing::is_one_error_line(
      run_cli({"aam", "blinks", testing::sample_video("pbiizn").string(), "--aam", aam, "-o", out}), "blinks", 1));
  testing::write_file(temp("not_a_video.mpg"), "not a video");
  EXPECT_TRUE(testing::is_one_error_line(
      run_cli({"aam", "blinks", temp("not_a_video.mpg").string(), "--aam", aam, "-o", out}), "not_a_video.mpg", 1));
  EXPECT_TRUE(testing::is_one_error_line(run_cli({"aam", "blinks", testing::sample_video("pbiizn").string(), "--aam",
                                                  temp("missing.aam").string(), "-o", out}),
                                         "missing.aam", 1));
  EXPECT_FALSE(fs::exists(out));
}

}  // namespace
}  // namespace lipmotion
