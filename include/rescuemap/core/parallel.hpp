#pragma once
// Block-parallel loops, the one way the library runs work on several threads.
// The thread count is always explicit (a parameter of the caller, never a
// global default): a TBB task_arena of exactly that size runs the blocks (one kept
// per calling thread and size: making one per loop cost more than small loops do), so
// a library call never takes more cores than it was given, whatever else in the
// process uses TBB. Results stay identical for every thread count as long as
// each block writes only its own outputs (the callers reduce per block and
// combine the blocks in order).

#include <algorithm>
#include <cstddef>

namespace rescuemap {

namespace detail {
using BlockBody = void (*)(const void* fn, std::size_t block);
// Runs body(fn, b) for b in [0, n_blocks) on `threads` threads (>= 2).
void run_blocks_parallel(int threads, std::size_t n_blocks, BlockBody body, const void* fn);
// Throws InvalidArgument unless threads is in [1, 1024].
void check_thread_count(int threads);
}  // namespace detail

// Calls fn(b) once for every block b in [0, n_blocks). With threads == 1 (or a
// single block) in block order on the calling thread; otherwise on `threads`
// threads, blocks in any order and concurrently. An exception thrown by fn
// propagates to the caller (the other blocks may or may not have run).
// threads in [1, 1024].
template <typename Fn>
void for_each_block(int threads, std::size_t n_blocks, const Fn& fn) {
  detail::check_thread_count(threads);
  if (threads == 1 || n_blocks <= 1) {
    for (std::size_t b = 0; b < n_blocks; ++b) fn(b);
    return;
  }
  detail::run_blocks_parallel(
      threads, n_blocks, [](const void* f, std::size_t b) { (*static_cast<const Fn*>(f))(b); }, &fn);
}

// for_each_block over the items [0, n) in blocks of `block` items (the last one
// shorter): fn(begin, end) per block. block >= 1.
template <typename Fn>
void for_each_range(int threads, std::size_t n, std::size_t block, const Fn& fn) {
  block = std::max<std::size_t>(block, 1);
  for_each_block(threads, (n + block - 1) / block,
                 [&](std::size_t b) { fn(b * block, std::min(n, (b + 1) * block)); });
}

}  // namespace rescuemap
