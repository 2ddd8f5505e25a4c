#include "core/log.hpp"

#include <unistd.h>
#include <cstdio>

namespace lipmotion {
namespace {

std::atomic<Verbosity> current_verbosity{Verbosity::normal};
std::atomic<ProgressFormat> current_progress_format{ProgressFormat::automatic};
std::mutex stderr_mutex;

}  // namespace

void set_verbosity(Verbosity v) { current_verbosity = v; }
void set_progress_format(ProgressFormat format) { current_progress_format = format; }
ProgressFormat progress_format() { return current_progress_format; }
Verbosity verbosity() { return current_verbosity; }

void write_warning(const std::string& message) {
  if (verbosity() == Verbosity::quiet) return;
  const std::lock_guard lock(stderr_mutex);
  std::fprintf(stderr, "lipmotion: warning: %s\n", message.c_str());
}

void write_info(const std::string& message) {
  const std::lock_guard lock(stderr_mutex);
  std::fprintf(stderr, "lipmotion: %s\n", message.c_str());
}

void write_summary(const std::string& message) {
  // stdout and stderr may be the same terminal: keep the lines whole and in order.
  const std::lock_guard lock(stderr_mutex);
  std::fprintf(stdout, "%s\n", message.c_str());
  std::fflush(stdout);
}

Progress::Progress(std::string label, std::size_t total)
    : label_(std::move(label)),
      total_(total),
      enabled_(progress_format() == ProgressFormat::automatic && verbosity() != Verbosity::quiet &&
               ::isatty(STDERR_FILENO) == 1),
      json_(progress_format() == ProgressFormat::json),
      start_(std::chrono::steady_clock::now()),
      last_draw_(start_) {
  if (json_) write_json(0);
}

Progress::~Progress() {
  if (json_) {
    const std::lock_guard lock(mutex_);
    write_json(done_.load());
    return;
  }
  if (!drawn_) return;
  draw(done_.load());
  const std::lock_guard lock(stderr_mutex);
  std::fputc('\n', stderr);
}

void Progress::advance(std::size_t steps) {
  const std::size_t done = done_ += steps;
  if (!enabled_ && !json_) return;
  const auto now = std::chrono::steady_clock::now();
  const std::lock_guard lock(mutex_);
  if (json_) {
    if (done < total_ && now - last_draw_ < std::chrono::milliseconds(100)) return;
    last_draw_ = now;
    write_json(done);
    return;
  }
  if (now - start_ < std::chrono::seconds(1) || now - last_draw_ < std::chrono::milliseconds(100)) return;
  last_draw_ = now;
  draw(done);
}

void Progress::draw(std::size_t done) {
  const std::lock_guard lock(stderr_mutex);
  const double percent = total_ ? 100.0 * static_cast<double>(done) / static_cast<double>(total_) : 100.0;
  const double elapsed = std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
  std::string left;
  if (done > 0 && done < total_) {
    const auto seconds = static_cast<long>(elapsed * static_cast<double>(total_ - done) / static_cast<double>(done));
    left = fmt::format(", {}:{:02} left", seconds / 60, seconds % 60);
  }
  // Trailing spaces clear what a longer previous line left.
  std::fprintf(stderr, "\r%s: %zu/%zu (%.0f%%)%s    ", label_.c_str(), done, total_, percent, left.c_str());
  std::fflush(stderr);
  drawn_ = true;
}

void Progress::write_json(std::size_t done) {
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
  std::string stage;
  for (const char c : label_) {
    if (c == '"' || c == '\\') stage += '\\';
    if (static_cast<unsigned char>(c) >= 0x20) stage += c;
  }
  const std::lock_guard lock(stderr_mutex);
  std::fprintf(stderr, "{\"stage\":\"%s\",\"done\":%zu,\"total\":%zu,\"seconds\":%.3f}\n", stage.c_str(), done, total_,
               seconds);
  std::fflush(stderr);
}

}  // namespace lipmotion
