// The CLI's own behaviour (CONTRACT §1, §9): help, version, usage errors and their exit codes.
#include <gtest/gtest.h>

#include "support/test_support.hpp"

namespace lipmotion {
namespace {

using testing::run_cli;

TEST(Cli, HelpListsTheSubcommandsAndSucceeds) {
  const auto r = run_cli({"--help"});
  EXPECT_EQ(r.exit_code, 0);
  EXPECT_NE(r.out.find("Usage: lipmotion"), std::string::npos);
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
