// Data-parallel loops over both cores. Work items must write only their own slots, so results
// do not depend on scheduling (the same inputs give the same outputs).
#pragma once

#include <cstddef>
#include <functional>

namespace lipmotion {

// Threads to use: the count set by set_default_thread_count() (a command's --jobs), else
// LIPMOTION_THREADS if set, else the hardware's count.
unsigned default_thread_count();
// 0 goes back to LIPMOTION_THREADS or the hardware's count.
void set_default_thread_count(unsigned threads);

// Calls body(i) for i in [0, count) on up to `threads` threads (0: default_thread_count()).
// The first exception thrown by any item is rethrown after all threads stop.
void parallel_for(std::size_t count, const std::function<void(std::size_t)>& body, unsigned threads = 0);

}  // namespace lipmotion
