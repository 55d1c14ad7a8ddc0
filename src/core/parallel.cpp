#include "rescuemap/core/parallel.hpp"

#include <memory>
#include <vector>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include "rescuemap/core/error.hpp"

namespace rescuemap::detail {

void check_thread_count(int threads) { require_in_range("threads", threads, 1, 1024); }

namespace {
// The arena of `threads` threads for the calling thread, made on its first use and kept
// until the thread ends. A fresh tbb::task_arena per loop (as before 2026-12-25) cost
// 70-130 us per call on the 2-core machine, more than 8 blocks of 6 us of work took on
// one thread, and 100-290 us beside a busy process; a kept one costs under 1 us. ICP runs
// several loops per iteration, so that was seconds per run (docs/benchmarks.md). One
// arena per calling thread keeps what a fresh one gave: concurrent callers (the mapper
// and its loop detection) each get their own `threads`, never each other's.
tbb::task_arena& arena_for(int threads) {
  thread_local std::vector<std::unique_ptr<tbb::task_arena>> arenas;
  const auto k = static_cast<std::size_t>(threads);
  if (arenas.size() <= k) arenas.resize(k + 1);
  if (!arenas[k]) arenas[k] = std::make_unique<tbb::task_arena>(threads);
  return *arenas[k];
}
}  // namespace

void run_blocks_parallel(int threads, std::size_t n_blocks, BlockBody body, const void* fn) {
  // One block per task (grain 1): the callers size their blocks (hundreds to
  // thousands of items), so the partitioner only balances whole blocks.
  tbb::task_arena& arena = arena_for(threads);
  arena.execute([&] {
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, n_blocks, 1), [&](const tbb::blocked_range<std::size_t>& r) {
      for (std::size_t b = r.begin(); b != r.end(); ++b) body(fn, b);
    });
  });
}

}  // namespace rescuemap::detail
