// `lipmotion aam blinks`: the blinks of a few embedded clips learnt into a blinks file; and how it
// fails.
#include <gtest/gtest.h>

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
