// The CLI's own behaviour (docs/CLI.md): help, version, usage errors and their exit codes.
#include <map>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "support/test_support.hpp"

namespace lipmotion {
namespace {

using testing::run_cli;

// The names a subcommand list shows: the first word of each line after "Subcommands:".
std::vector<std::string> listed_subcommands(const std::string& help) {
  std::vector<std::string> names;
  const auto start = help.find("Subcommands:");
  if (start == std::string::npos) return names;
  std::istringstream lines(help.substr(start));
  std::string line;
  std::getline(lines, line);
  while (std::getline(lines, line)) {
    std::istringstream words(line);
    std::string name;
    if (words >> name) names.push_back(name);
  }
  return names;
}

TEST(Cli, HelpListsTheSubcommandsAndSucceeds) {
  const auto r = run_cli({"--help"});
  EXPECT_EQ(r.exit_code, 0);
  EXPECT_NE(r.out.find("Usage: lipmotion"), std::string::npos);
  // Every subcommand of docs/CLI.md, "Subcommands", with its summary, and no other.
  const std::set<std::string> expected = {
      "mfcc",   "aligner",  "align",  "recognize", "listen",  "phones",  "labels", "aam",   "train",     "generate",
      "stream", "evaluate", "export", "say",       "animate", "speaker", "survey", "serve", "completion"};
  const auto listed = listed_subcommands(r.out);
  EXPECT_EQ(std::set<std::string>(listed.begin(), listed.end()), expected) << r.out;
  EXPECT_EQ(listed.size(), expected.size()) << "a subcommand listed twice:\n" << r.out;
  EXPECT_NE(r.out.find("Align a transcript's words and phones to speech"), std::string::npos) << r.out;

  // Each group lists its members.
  const std::map<std::string, std::set<std::string>> groups = {
      {"aam", {"annotate", "build", "track", "render", "inspect", "preview", "evaluate", "head-motion", "blinks"}},
      {"aligner", {"train", "evaluate"}},
      {"export", {"calibrate"}},
      {"speaker", {"plan", "clip", "build"}},
      {"survey", {"prepare", "serve", "analyse"}}};
  for (const auto& [group, members] : groups) {
    const auto g = run_cli({group, "--help"});
    EXPECT_EQ(g.exit_code, 0) << group;
    const auto names = listed_subcommands(g.out);
    EXPECT_EQ(std::set<std::string>(names.begin(), names.end()), members) << group << ":\n" << g.out;
  }
}

TEST(Cli, VersionPrintsTheProjectVersion) {
  const auto r = run_cli({"--version"});
  EXPECT_EQ(r.exit_code, 0);
  EXPECT_NE(r.out.find('.'), std::string::npos);
}

TEST(Cli, NoSubcommandIsAUsageError) {
  const auto r = run_cli({});
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_EQ(r.err.rfind("lipmotion: error: ", 0), 0u) << r.err;
  EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1);
}

TEST(Cli, UnknownSubcommandIsAUsageError) {
  const auto r = run_cli({"no-such-command"});
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_EQ(r.err.rfind("lipmotion: error: ", 0), 0u) << r.err;
}

}  // namespace
}  // namespace lipmotion
