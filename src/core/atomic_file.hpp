// Atomic output: every file lipmotion writes goes to a temporary file in the same folder and is
// renamed over the target only when complete, so a failed run leaves the old file or none.
#pragma once

#include <filesystem>
#include <fstream>
#include <functional>
#include <initializer_list>
#include <span>
#include <string_view>

namespace lipmotion {

class AtomicOutput {
 public:
  explicit AtomicOutput(std::filesystem::path target, bool binary = false);
  AtomicOutput(const AtomicOutput&) = delete;
  AtomicOutput& operator=(const AtomicOutput&) = delete;
  ~AtomicOutput();  // removes the temporary file unless commit() succeeded

  std::ostream& stream() { return stream_; }
  const std::filesystem::path& target() const { return target_; }
  // Flushes, checks for write errors and renames the temporary file over the target.
  void commit();

 private:
  std::filesystem::path target_;
  std::filesystem::path temporary_;
  std::ofstream stream_;
  bool committed_ = false;
};

// Writes the file through `write` atomically.
void write_atomically(const std::filesystem::path& target, const std::function<void(std::ostream&)>& write,
                      bool binary = false);
void write_text_atomically(const std::filesystem::path& target, std::string_view text);

// Throws a UsageError if `output` names the same file as one of `inputs`.
void ensure_not_an_input(const std::filesystem::path& output, std::span<const std::filesystem::path> inputs);
void ensure_not_an_input(const std::filesystem::path& output, std::initializer_list<std::filesystem::path> inputs);

// Creates the folder (and its parents) for an output, with a clear error on failure.
void ensure_directory(const std::filesystem::path& dir);

// A hidden folder inside `dir` (which must exist) where a command writes a set of files
// complete before renaming them into `dir`, so that none is replaced before all are ready; it
// is removed, with whatever is left in it, when the object goes.
class StagingFolder {
 public:
  explicit StagingFolder(const std::filesystem::path& dir);
  StagingFolder(const StagingFolder&) = delete;
  StagingFolder& operator=(const StagingFolder&) = delete;
  ~StagingFolder();
  const std::filesystem::path& path() const { return path_; }

 private:
  std::filesystem::path path_;
};

}  // namespace lipmotion
