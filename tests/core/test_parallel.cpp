// for_each_block / for_each_range: every block exactly once, any thread count.

#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <mutex>
#include <set>
#include <stdexcept>
#include <thread>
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

// The arenas are kept per calling thread and thread count (core/parallel.cpp): a loop
// never runs on more threads than it asked for, however often and from however many
// callers it runs, and nested loops still run every block.
TEST(ForEachBlock, KeptArenasHoldTheThreadCountAcrossCallsAndCallers) {
  auto threads_seen = [](int threads) {
    std::mutex m;
    std::set<std::thread::id> ids;
    for_each_block(threads, 64, [&](std::size_t) {
      std::this_thread::sleep_for(std::chrono::microseconds(200));  // so that idle workers would join
      std::lock_guard<std::mutex> lock(m);
      ids.insert(std::this_thread::get_id());
    });
    return ids.size();
  };
  for (int round = 0; round < 3; ++round)
    for (int threads : {2, 3, 1, 2}) EXPECT_LE(threads_seen(threads), static_cast<std::size_t>(threads));
  std::atomic<std::size_t> worst{0};
  std::vector<std::thread> callers;
  for (int c = 0; c < 3; ++c)
    callers.emplace_back([&] {
      for (int k = 0; k < 5; ++k) {
        const std::size_t n = threads_seen(2);
        std::size_t w = worst.load();
        while (n > w && !worst.compare_exchange_weak(w, n)) {
        }
      }
    });
  for (auto& t : callers) t.join();
  EXPECT_LE(worst.load(), 2U);
  std::vector<std::atomic<int>> seen(8 * 8);
  for_each_block(2, 8, [&](std::size_t outer) {
    for_each_block(2, 8, [&](std::size_t inner) { seen[outer * 8 + inner].fetch_add(1); });
  });
  for (const auto& s : seen) EXPECT_EQ(s.load(), 1);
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
