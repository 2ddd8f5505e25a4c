#include <unistd.h>
#include <cstdio>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "core/log.hpp"
#include "support/test_support.hpp"

namespace lipmotion {
namespace {

class ProgressTest : public testing::TempDirTest {
 protected:
  // What `body` writes on stderr.
  std::string stderr_of(const std::function<void()>& body) {
    const auto file = temp("stderr.txt");
    std::fflush(stderr);
    const int saved = dup(STDERR_FILENO);
    FILE* capture = std::fopen(file.c_str(), "w");
    dup2(fileno(capture), STDERR_FILENO);
    body();
    std::fflush(stderr);
    dup2(saved, STDERR_FILENO);
    close(saved);
    std::fclose(capture);
    return testing::file_contents(file);
  }
};

TEST_F(ProgressTest, JsonLinesStartAtZeroAndEndAtTheTotal) {
  set_progress_format(ProgressFormat::json);
  const std::string text = stderr_of([] {
    Progress progress("tracking \"clips\"", 3);
    for (int i = 0; i < 3; ++i) progress.advance();
  });
  set_progress_format(ProgressFormat::automatic);
  std::vector<nlohmann::json> lines;
  std::size_t start = 0;
  for (std::size_t end; (end = text.find('\n', start)) != std::string::npos; start = end + 1)
    lines.push_back(nlohmann::json::parse(text.substr(start, end - start)));
  ASSERT_GE(lines.size(), 2u) << text;
  EXPECT_EQ(lines.front()["done"], 0);
  EXPECT_EQ(lines.back()["done"], 3);
  for (const auto& line : lines) {
    EXPECT_EQ(line["stage"], "tracking \"clips\"");
    EXPECT_EQ(line["total"], 3);
    EXPECT_GE(line["seconds"].get<double>(), 0.0);
  }
}

TEST_F(ProgressTest, NothingWhenSwitchedOffOrNotATerminal) {
  for (const ProgressFormat format : {ProgressFormat::none, ProgressFormat::automatic}) {
    set_progress_format(format);
    const std::string text = stderr_of([] {
      Progress progress("work", 2);
      progress.advance(2);
    });
    EXPECT_EQ(text, "") << "stderr is a file here, not a terminal";
  }
  set_progress_format(ProgressFormat::automatic);
}

}  // namespace
}  // namespace lipmotion
