#include "core/log.hpp"

#include <cstdio>
#include <unistd.h>

namespace lipmotion {
namespace {

std::atomic<Verbosity> current_verbosity{Verbosity::normal};
std::mutex stderr_mutex;

}  // namespace

void set_verbosity(Verbosity v) { current_verbosity = v; }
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
      enabled_(verbosity() != Verbosity::quiet && ::isatty(STDERR_FILENO) == 1),
      start_(std::chrono::steady_clock::now()),
      last_draw_(start_) {}

Progress::~Progress() {
  if (!drawn_) return;
  draw(done_.load());
  const std::lock_guard lock(stderr_mutex);
  std::fputc('\n', stderr);
}

void Progress::advance(std::size_t steps) {
  const std::size_t done = done_ += steps;
  if (!enabled_) return;
  const auto now = std::chrono::steady_clock::now();
  const std::lock_guard lock(mutex_);
  if (now - start_ < std::chrono::seconds(1) || now - last_draw_ < std::chrono::milliseconds(100)) return;
  last_draw_ = now;
  draw(done);
}

void Progress::draw(std::size_t done) {
  const std::lock_guard lock(stderr_mutex);
  const double percent = total_ ? 100.0 * static_cast<double>(done) / static_cast<double>(total_) : 100.0;
  std::fprintf(stderr, "\r%s: %zu/%zu (%.0f%%)", label_.c_str(), done, total_, percent);
  std::fflush(stderr);
  drawn_ = true;
}

}  // namespace lipmotion
