// `lipmotion survey prepare | serve | analyse` from the command line: help, and the clear one-line
// failures on bad pools, test files, databases and options (the live server is driven over HTTP
// in tests/survey/session_test.cpp).
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "support/test_support.hpp"

namespace lipmotion {
namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;
using testing::is_one_error_line;
using testing::run_cli;

class SurveyCli : public testing::TempDirTest {
 protected:
  void put(const std::string& name, const std::string& content) {
    fs::create_directories(temp(name).parent_path());
    testing::write_file(temp(name), content);
  }
  // A test file over two stand-in "videos" (serve checks that they exist, not what they hold).
  fs::path hand_made_test() {
    put("pool/c1.real.mp4", "not really a video");
    put("pool/c1.dpds.mp4", "nor this");
    put("survey.json", R"({"format": "lipmotion-survey", "version": 1, "test_id": "00112233aabbccdd", "seed": 1,
      "methods": ["real", "dpds"], "clips": ["c1"],
      "videos": [{"id": "0011223344556677", "clip": "c1", "method": "real", "file": "pool/c1.real.mp4", "bytes": 18, "seconds": 3},
                 {"id": "8899aabbccddeeff", "clip": "c1", "method": "dpds", "file": "pool/c1.dpds.mp4", "bytes": 8, "seconds": 3}]})");
    return temp("survey.json");
  }
};

TEST_F(SurveyCli, HelpDescribesTheCommands) {
  const auto top = run_cli({"survey", "--help"});
  EXPECT_EQ(top.exit_code, 0);
  EXPECT_THAT(top.out, HasSubstr("prepare"));
  EXPECT_THAT(top.out, HasSubstr("serve"));
  EXPECT_THAT(top.out, HasSubstr("analyse"));
  const auto serve = run_cli({"survey", "serve", "--help"});
  EXPECT_EQ(serve.exit_code, 0);
  EXPECT_THAT(serve.out, HasSubstr("--db"));
  EXPECT_THAT(serve.out, HasSubstr("--port"));
  EXPECT_THAT(serve.out, HasSubstr("Ctrl-C"));
  EXPECT_THAT(serve.out, HasSubstr("--timeout"));
  EXPECT_THAT(serve.out, HasSubstr("--max-connections"));
  const auto prepare = run_cli({"survey", "prepare", "--help"});
  EXPECT_THAT(prepare.out, HasSubstr("CLIP.METHOD.mp4"));
}

TEST_F(SurveyCli, PrepareFailsClearlyAndLeavesNothing) {
  const auto missing = run_cli({"survey", "prepare", temp("nowhere").string(), "-o", temp("survey.json").string()});
  EXPECT_TRUE(is_one_error_line(missing, "no such pool", 1));

  put("pool/c1.real.mp4", "not a video at all");
  put("pool/c1.dpds.mp4", "nor this one");
  const auto unreadable = run_cli({"survey", "prepare", temp("pool").string(), "-o", temp("survey.json").string()});
  EXPECT_TRUE(is_one_error_line(unreadable, "not a media file FFmpeg can read", 1));
  EXPECT_FALSE(fs::exists(temp("survey.json")));

  const auto onto_input = run_cli(
      {"survey", "prepare", temp("pool").string(), "--methods", "real,dpds", "-o", temp("pool/c1.real.mp4").string()});
  EXPECT_TRUE(is_one_error_line(onto_input, "would overwrite an input", 2));
  EXPECT_EQ(fs::file_size(temp("pool/c1.real.mp4")), 18u);

  put("pool/c2.real.mp4", "x");
  const auto incomplete = run_cli({"survey", "prepare", temp("pool").string(), "-o", temp("survey.json").string()});
  EXPECT_TRUE(is_one_error_line(incomplete, "c2 (no dpds)", 1));

  const auto one_method = run_cli({"survey", "prepare", temp("pool").string(), "--methods", "real", "-o", "x.json"});
  EXPECT_TRUE(is_one_error_line(one_method, "at least two", 2));
}

TEST_F(SurveyCli, ServeRefusesBadTestsDatabasesAndPorts) {
  const fs::path test = hand_made_test();
  const auto no_test = run_cli({"survey", "serve", temp("none.json").string(), "--db", temp("r.sqlite").string()});
  EXPECT_TRUE(is_one_error_line(no_test, "none.json", 1));

  put("other.json", R"({"format": "something else"})");
  const auto foreign = run_cli({"survey", "serve", temp("other.json").string(), "--db", temp("r.sqlite").string()});
  EXPECT_TRUE(is_one_error_line(foreign, "not a lipmotion test file", 1));

  put("broken.json", R"({"format": "lipmotion-survey", "version": 1, "test_id": "x", "seed": 1, "methods": ["real"]})");
  const auto broken = run_cli({"survey", "serve", temp("broken.json").string(), "--db", temp("r.sqlite").string()});
  EXPECT_TRUE(is_one_error_line(broken, "broken.json", 1));

  put("notes.sqlite", "some notes, not a database, but long enough to be read as a header by SQLite....\n");
  const auto text_db =
      run_cli({"survey", "serve", test.string(), "--db", temp("notes.sqlite").string(), "--port", "0"});
  EXPECT_TRUE(is_one_error_line(text_db, "not an SQLite database", 1));

  const auto onto_test = run_cli({"survey", "serve", test.string(), "--db", test.string()});
  EXPECT_TRUE(is_one_error_line(onto_test, "survey.json", 2));

  const auto port = run_cli({"survey", "serve", test.string(), "--db", temp("r.sqlite").string(), "--port", "70000"});
  EXPECT_TRUE(is_one_error_line(port, "not a TCP port", 2));
  const auto timeout = run_cli({"survey", "serve", test.string(), "--db", temp("r.sqlite").string(), "--timeout", "0"});
  EXPECT_TRUE(is_one_error_line(timeout, "--timeout 0 is not between 1 and 3600 seconds", 2));
  const auto connections =
      run_cli({"survey", "serve", test.string(), "--db", temp("r.sqlite").string(), "--max-connections", "0"});
  EXPECT_TRUE(is_one_error_line(connections, "--max-connections 0 is not between 1 and 100000", 2));
  EXPECT_FALSE(fs::exists(temp("r.sqlite")));
}

TEST_F(SurveyCli, AnalyseRefusesWhatIsNotAResponseDatabase) {
  const auto missing = run_cli({"survey", "analyse", temp("none.sqlite").string(), "-o", temp("report").string()});
  EXPECT_TRUE(is_one_error_line(missing, "no such response database", 1));
  put("notes.sqlite", "some notes, not a database, but long enough to be read as a header by SQLite....\n");
  const auto text = run_cli({"survey", "analyse", temp("notes.sqlite").string(), "-o", temp("report").string()});
  EXPECT_TRUE(is_one_error_line(text, "notes.sqlite: not an SQLite database", 1));
  EXPECT_FALSE(fs::exists(temp("report/report.md")));
  const auto usage = run_cli({"survey", "analyse", temp("notes.sqlite").string()});
  EXPECT_EQ(usage.exit_code, 2);
}

}  // namespace
}  // namespace lipmotion
