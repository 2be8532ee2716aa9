#pragma once
// Runs a callable inside a TBB arena of a given size, to compare results across thread counts.
#include <tbb/task_arena.h>

#include <utility>

namespace rescan::points::testing {

template <typename F>
auto withThreads(int threads, F&& f) {
  tbb::task_arena arena(threads);
  return arena.execute(std::forward<F>(f));
}

}  // namespace rescan::points::testing
