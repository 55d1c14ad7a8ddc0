// for_each_block / for_each_range: every block exactly once, any thread count.

#include <gtest/gtest.h>

#include <atomic>
#include <stdexcept>
#include <vector>

#include "rescuemap/core/error.hpp"
#include "rescuemap/core/parallel.hpp"

namespace rescuemap {
namespace {

TEST(ForEachBlock, EveryBlockOnceForEveryThreadCount) {
  for (int threads : {1, 2, 3, 8})
    for (std::size_t n : {0UL, 1UL, 2UL, 7UL, 1000UL}) {
      std::vector<std::atomic<int>> seen(n);
      for_each_block(threads, n, [&](std::size_t b) { seen[b].fetch_add(1); });
      for (std::size_t b = 0; b < n; ++b) EXPECT_EQ(seen[b].load(), 1) << threads << " threads, block " << b;
    }
}

TEST(ForEachBlock, OneThreadRunsInOrderOnTheCaller) {
  std::vector<std::size_t> order;
  for_each_block(1, 5, [&](std::size_t b) { order.push_back(b); });
  EXPECT_EQ(order, (std::vector<std::size_t>{0, 1, 2, 3, 4}));
}

TEST(ForEachBlock, ExceptionsPropagateAndThreadsAreChecked) {
  EXPECT_THROW(for_each_block(2, 100, [](std::size_t b) { if (b == 37) throw std::runtime_error("block"); }),
               std::runtime_error);
  EXPECT_THROW(for_each_block(0, 3, [](std::size_t) {}), InvalidArgument);
  EXPECT_THROW(for_each_block(1025, 3, [](std::size_t) {}), InvalidArgument);
}

TEST(ForEachRange, CoversTheItemsInBlocks) {
  for (int threads : {1, 2}) {
    std::vector<std::atomic<int>> seen(1001);
    std::atomic<int> short_blocks{0};
    for_each_range(threads, seen.size(), 100, [&](std::size_t begin, std::size_t end) {
      EXPECT_EQ(begin % 100, 0U);
      EXPECT_LE(end - begin, 100U);
      if (end - begin < 100) short_blocks.fetch_add(1);
      for (std::size_t i = begin; i < end; ++i) seen[i].fetch_add(1);
    });
    for (const auto& s : seen) EXPECT_EQ(s.load(), 1);
    EXPECT_EQ(short_blocks.load(), 1);  // the last block holds the 1 item left
  }
}

}  // namespace
}  // namespace rescuemap
