// Messages. Warnings (stderr) and a command's closing summary (stdout) show unless --quiet;
// info (stderr) only with --verbose. Progress bars show only on a terminal, for work that lasts
// long enough to need one, and never with --quiet. A command's result proper (a table it was
// asked for, a track streamed to stdout) is not a message: it prints whatever the verbosity.
#pragma once

#include <atomic>
#include <chrono>
#include <cstddef>
#include <mutex>
#include <string>

#include <fmt/format.h>

namespace lipmotion {

enum class Verbosity { quiet, normal, verbose };

void set_verbosity(Verbosity v);
Verbosity verbosity();

void write_warning(const std::string& message);
void write_info(const std::string& message);
void write_summary(const std::string& message);

template <typename... Args>
void warn(fmt::format_string<Args...> format, Args&&... args) {
  write_warning(fmt::format(format, std::forward<Args>(args)...));
}
// What a command did, in one line on stdout ("75 frames rendered, faces placed by the track").
template <typename... Args>
void summarise(fmt::format_string<Args...> format, Args&&... args) {
  if (verbosity() != Verbosity::quiet) write_summary(fmt::format(format, std::forward<Args>(args)...));
}
template <typename... Args>
void info(fmt::format_string<Args...> format, Args&&... args) {
  if (verbosity() == Verbosity::verbose) write_info(fmt::format(format, std::forward<Args>(args)...));
}

// How progress is shown: a bar on a terminal (automatic), JSON lines for a program that drives
// lipmotion (`--progress=json`: {"stage","done","total","seconds"} per line on stderr, at most ten a
// second and always the last), or not at all.
enum class ProgressFormat { automatic, json, none };
void set_progress_format(ProgressFormat format);
ProgressFormat progress_format();

// Thread-safe progress counter. Draws "label: 40/400 (10%), 1:05 left" on stderr once the work
// has run about a second, at most ten times a second, and only when stderr is a terminal; or
// writes JSON lines (ProgressFormat::json).
class Progress {
 public:
  Progress(std::string label, std::size_t total);
  ~Progress();
  Progress(const Progress&) = delete;
  Progress& operator=(const Progress&) = delete;
  void advance(std::size_t steps = 1);

 private:
  void draw(std::size_t done);
  void write_json(std::size_t done);
  std::string label_;
  std::size_t total_;
  std::atomic<std::size_t> done_{0};
  bool enabled_;
  bool json_;
  bool drawn_ = false;
  std::chrono::steady_clock::time_point start_;
  std::chrono::steady_clock::time_point last_draw_;
  std::mutex mutex_;
};

}  // namespace lipmotion
