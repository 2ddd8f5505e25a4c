// `cmake --install` into an empty prefix: the installed program finds the installed default
// speaker from its own path and animates text from any working folder, even once the prefix is
// moved; the man page and the shell completion come with it. The Debian package holds the same
// files and takes its dependencies from the libraries the binaries link.
#include <gtest/gtest.h>

#include "support/test_support.hpp"

namespace lipmotion::testing {
namespace {
namespace fs = std::filesystem;

class InstallTest : public TempDirTest {
 protected:
  fs::path build_dir() const { return lipmotion_binary().parent_path(); }
  void install(const fs::path& prefix) const {
    const CliResult installed =
        run_program({"/usr/bin/cmake", "--install", build_dir().string(), "--prefix", prefix.string()});
    ASSERT_EQ(installed.exit_code, 0) << installed.err;
  }
};

bool installed_program(const std::string& name) { return fs::exists(fs::path("/usr/bin") / name); }

TEST_F(InstallTest, TheInstalledProgramUsesTheInstalledSpeakerFromAnyFolder) {
  // Installed, then moved: nothing may depend on where the prefix was.
  ASSERT_NO_FATAL_FAILURE(install(temp("first")));
  const fs::path prefix = temp("prefix");
  fs::rename(temp("first"), prefix);
  const fs::path program = prefix / "bin" / "lipmotion";
  const fs::path speaker = prefix / "share" / "lipmotion" / "speakers" / "default";
  ASSERT_TRUE(fs::exists(program));
  for (const char* file : {"aligner.hmm", "face.aam", "dpds.json"}) EXPECT_TRUE(fs::exists(speaker / file)) << file;

  const fs::path elsewhere = temp("elsewhere");
  fs::create_directories(elsewhere);
  CliOptions how;
  how.working_dir = elsewhere;
  how.env = {{"LIPMOTION_SPEAKER", ""}};
  const CliResult animated = run_program(
      {program.string(), "animate", "--text", "bin blue at f two now", "-o", "a.mp4", "--track-out", "a.track.csv"}, {},
      how);
  ASSERT_EQ(animated.exit_code, 0) << animated.err;
  EXPECT_GT(fs::file_size(elsewhere / "a.mp4"), 1000u);
  // The dynamics model came from the installed speaker, not the source tree.
  EXPECT_NE(file_contents(elsewhere / "a.track.csv").find("# model=" + (speaker / "dpds.json").string()),
            std::string::npos)
      << file_contents(elsewhere / "a.track.csv").substr(0, 300);
}

TEST_F(InstallTest, TheManPageAndTheCompletionAreInstalledFromTheProgramsOwnTables) {
  const fs::path prefix = temp("prefix");
  ASSERT_NO_FATAL_FAILURE(install(prefix));
  const std::string completion = file_contents(prefix / "share" / "bash-completion" / "completions" / "lipmotion");
  // Every command's options, as the program has them: animate's exports, aam track's …
  for (const char* part : {"\"animate\") subs=\"\" opts=\"", "--cues", "--blendshapes", "\"aam track\")",
                           "complete -o filenames -F _lipmotion lipmotion"})
    EXPECT_NE(completion.find(part), std::string::npos) << part;
  // Completing "lipmotion an" in bash offers animate; "--mo" after animate offers --model.
  const CliResult completed =
      run_program({"/bin/bash", "-c",
                   "source \"$0\"; COMP_WORDS=(lipmotion an); COMP_CWORD=1; _lipmotion; echo \"${COMPREPLY[*]}\"; "
                   "COMP_WORDS=(lipmotion animate --mo); COMP_CWORD=2; _lipmotion; echo \"${COMPREPLY[*]}\"",
                   (prefix / "share" / "bash-completion" / "completions" / "lipmotion").string()});
  ASSERT_EQ(completed.exit_code, 0) << completed.err;
  EXPECT_EQ(completed.out, "animate\n--model\n");
  if (!installed_program("help2man")) GTEST_SKIP() << "help2man is not installed (scripts/setup): no man page";
  const std::string man = file_contents(prefix / "share" / "man" / "man1" / "lipmotion.1");
  EXPECT_NE(man.find(".TH LIPMOTION \"1\""), std::string::npos);
  EXPECT_NE(man.find("lipmotion animate"), std::string::npos);
  EXPECT_NE(man.find("\\-\\-cues"), std::string::npos) << "animate's own --help is in the page";
}

TEST_F(InstallTest, TheDebianPackageHoldsTheInstallAndDependsOnTheLinkedLibraries) {
  for (const char* program : {"cpack", "dpkg-deb", "dpkg-shlibdeps"})
    if (!installed_program(program)) GTEST_SKIP() << program << " is not installed (scripts/setup: dpkg-dev)";
  const fs::path out = temp("package");
  const CliResult packed = run_program(
      {"/usr/bin/cpack", "-G", "DEB", "--config", (build_dir() / "CPackConfig.cmake").string(), "-B", out.string()});
  ASSERT_EQ(packed.exit_code, 0) << packed.out << packed.err;
  fs::path deb;
  for (const auto& entry : fs::directory_iterator(out))
    if (entry.path().extension() == ".deb") deb = entry.path();
  ASSERT_FALSE(deb.empty()) << packed.out;

  const CliResult info = run_program({"/usr/bin/dpkg-deb", "--field", deb.string(), "Package", "Depends"});
  ASSERT_EQ(info.exit_code, 0) << info.err;
  EXPECT_NE(info.out.find("Package: lipmotion"), std::string::npos) << info.out;
  // From dpkg-shlibdeps (the linked libraries), and the dlopened eSpeak NG.
  for (const char* dependency : {"libc6", "libstdc++6", "libavcodec", "libfmt", "libespeak-ng1"})
    EXPECT_NE(info.out.find(dependency), std::string::npos) << dependency << " in " << info.out;

  const CliResult listing = run_program({"/usr/bin/dpkg-deb", "--contents", deb.string()});
  ASSERT_EQ(listing.exit_code, 0) << listing.err;
  for (const char* file :
       {"./usr/bin/lipmotion", "./usr/share/lipmotion/speakers/default/face.aam",
        "./usr/share/lipmotion/speakers/default/dpds.json", "./usr/share/bash-completion/completions/lipmotion"})
    EXPECT_NE(listing.out.find(file), std::string::npos) << file;

  // Unpacked anywhere, its program runs and finds its own speaker.
  const fs::path root = temp("root");
  const CliResult unpacked = run_program({"/usr/bin/dpkg-deb", "--extract", deb.string(), root.string()});
  ASSERT_EQ(unpacked.exit_code, 0) << unpacked.err;
  const CliResult version = run_program({(root / "usr" / "bin" / "lipmotion").string(), "--version"});
  EXPECT_EQ(version.exit_code, 0) << version.err;
  EXPECT_NE(version.out.find("0."), std::string::npos) << version.out;
}

}  // namespace
}  // namespace lipmotion::testing
