#include "core/parallel.hpp"

#include <algorithm>
#include <atomic>
#include <cstdlib>
#include <exception>
#include <mutex>
#include <thread>
#include <vector>

#include "core/text.hpp"

namespace lipmotion {

namespace {
std::atomic<unsigned> chosen_thread_count{0};
}  // namespace

void set_default_thread_count(unsigned threads) { chosen_thread_count = threads; }

unsigned default_thread_count() {
  if (const unsigned chosen = chosen_thread_count; chosen > 0) return chosen;
  if (const char* env = std::getenv("LIPMOTION_THREADS")) {
    if (const auto n = parse_integer(env); n && *n > 0 && *n <= 256) return static_cast<unsigned>(*n);
  }
  return std::max(1u, std::thread::hardware_concurrency());
}

void parallel_for(std::size_t count, const std::function<void(std::size_t)>& body, unsigned threads) {
  if (threads == 0) threads = default_thread_count();
  threads = static_cast<unsigned>(std::min<std::size_t>(threads, count));
  if (threads <= 1) {
    for (std::size_t i = 0; i < count; ++i) body(i);
    return;
  }
  std::atomic<std::size_t> next{0};
  std::atomic<bool> failed{false};
  std::exception_ptr first_error;
  std::mutex error_mutex;
  const auto worker = [&]() {
    for (;;) {
      const std::size_t i = next++;
      if (i >= count || failed) return;
      try {
        body(i);
      } catch (...) {
        const std::lock_guard lock(error_mutex);
        if (!first_error) first_error = std::current_exception();
        failed = true;
      }
    }
  };
  std::vector<std::jthread> pool;
  for (unsigned t = 1; t < threads; ++t) pool.emplace_back(worker);
  worker();
  pool.clear();
  if (first_error) std::rethrow_exception(first_error);
}

}  // namespace lipmotion
