#include "rescuemap/core/parallel.hpp"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include "rescuemap/core/error.hpp"

namespace rescuemap::detail {

void check_thread_count(int threads) { require_in_range("threads", threads, 1, 1024); }

void run_blocks_parallel(int threads, std::size_t n_blocks, BlockBody body, const void* fn) {
  // One block per task (grain 1): the callers size their blocks (hundreds to
  // thousands of items), so the partitioner only balances whole blocks.
  tbb::task_arena arena(threads);
  arena.execute([&] {
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, n_blocks, 1), [&](const tbb::blocked_range<std::size_t>& r) {
      for (std::size_t b = r.begin(); b != r.end(); ++b) body(fn, b);
    });
  });
}

}  // namespace rescuemap::detail
