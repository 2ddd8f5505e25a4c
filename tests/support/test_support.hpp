// Helpers shared by the tests: where the embedded data lives, a fresh temporary folder per test,
// and running the lipmotion CLI as a user would.
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include <gtest/gtest.h>

namespace lipmotion::testing {

std::filesystem::path source_dir();
// data/grid_s1 in the repository: the embedded GRID sample.
std::filesystem::path sample_dir();
std::filesystem::path sample_video(const std::string& id);  // data/grid_s1/video/ID.mpg
std::filesystem::path sample_align(const std::string& id);  // data/grid_s1/align/ID.align
// The embedded clips' IDs, sorted.
std::vector<std::string> sample_ids();
// A shipped model: models/grid_s1/FILE in the repository.
std::filesystem::path shipped_model_file(const std::string& file);
// ../shared/data/grid_s1 beside the repository (or $LIPMOTION_GRID_CORPUS), or empty when
// absent (a fresh clone): tests that need it skip.
std::filesystem::path shared_corpus_dir();

struct CliResult {
  int exit_code = -1;
  std::string out;  // stdout
  std::string err;  // stderr
};
// How to run it beyond its arguments.
struct CliOptions {
  std::filesystem::path working_dir;                     // default: the test's own
  std::vector<std::pair<std::string, std::string>> env;  // set (or, with an empty value, unset)
  double kill_after_seconds = 0;                         // > 0: SIGKILL it then, if still running
  std::string kill_when_err_has;                         // not empty: SIGKILL it once stderr holds this
};
// Runs the built lipmotion with `args` (no shell), with stdin from `input` when given.
CliResult run_cli(const std::vector<std::string>& args, const std::string& input = {}, const CliOptions& how = {});
// Runs another program (argv[0] a path) the same way.
CliResult run_program(const std::vector<std::string>& argv, const std::string& input = {}, const CliOptions& how = {});
// The built lipmotion's path.
std::filesystem::path lipmotion_binary();
// Whether the command failed as docs/CLI.md says: exit `exit_code` (1 runtime, 2 usage) after
// exactly one line on stderr, "lipmotion: error: …", that contains `part`.
::testing::AssertionResult is_one_error_line(const CliResult& result, const std::string& part, int exit_code);

// A test fixture with its own empty temporary folder, removed afterwards.
class TempDirTest : public ::testing::Test {
 protected:
  void SetUp() override;
  void TearDown() override;
  std::filesystem::path temp(const std::string& name) const { return dir_ / name; }
  const std::filesystem::path& temp_dir() const { return dir_; }

 private:
  std::filesystem::path dir_;
};

// The whole file, byte for byte. Throws (failing the test with the file's name) when it is missing
// or unreadable: every test reads a file it expects a command to have written, and must not pass
// by comparing against an empty string.
std::string file_contents(const std::filesystem::path& file);
// Writes `content` to `file` byte for byte (test inputs, good and bad).
void write_file(const std::filesystem::path& file, const std::string& content);

// A 16-bit PCM mono WAV file of `samples` (made-up test audio).
void write_wav(const std::filesystem::path& file, const std::vector<std::int16_t>& samples, int sample_rate = 16000);

// Files in a folder (recursively), for checking that a failed command left nothing behind.
std::vector<std::filesystem::path> list_files(const std::filesystem::path& dir);

}  // namespace lipmotion::testing
