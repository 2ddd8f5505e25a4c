// `cmake --install` into an empty prefix: the installed program finds the installed default
// speaker from its own path and animates text from any working folder.
#include <gtest/gtest.h>

#include "support/test_support.hpp"

namespace lipmotion::testing {
namespace {
namespace fs = std::filesystem;

class InstallTest : public TempDirTest {};

TEST_F(InstallTest, TheInstalledProgramUsesTheInstalledSpeakerFromAnyFolder) {
  const fs::path prefix = temp("prefix");
  const CliResult installed =
      run_program({"/usr/bin/cmake", "--install", lipmotion_binary().parent_path().string(), "--prefix", prefix.string()});
  ASSERT_EQ(installed.exit_code, 0) << installed.err;
  const fs::path program = prefix / "bin" / "lipmotion";
  const fs::path speaker = prefix / "share" / "lipmotion" / "speakers" / "default";
  ASSERT_TRUE(fs::exists(program));
  for (const char* file : {"aligner.hmm", "face.aam", "dpds.json"}) EXPECT_TRUE(fs::exists(speaker / file)) << file;

  const fs::path elsewhere = temp("elsewhere");
  fs::create_directories(elsewhere);
  CliOptions how;
  how.working_dir = elsewhere;
  how.env = {{"LIPMOTION_SPEAKER", ""}};
  const CliResult animated =
      run_program({program.string(), "animate", "--text", "bin blue at f two now", "-o", "a.mp4", "--track-out", "a.track.csv"},
                  {}, how);
  ASSERT_EQ(animated.exit_code, 0) << animated.err;
  EXPECT_GT(fs::file_size(elsewhere / "a.mp4"), 1000u);
  // The dynamics model came from the installed speaker, not the source tree.
  EXPECT_NE(file_contents(elsewhere / "a.track.csv").find("# model=" + (speaker / "dpds.json").string()), std::string::npos)
      << file_contents(elsewhere / "a.track.csv").substr(0, 300);
}

}  // namespace
}  // namespace lipmotion::testing
