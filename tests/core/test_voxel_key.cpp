// The voxel-key unit: cell coordinates, the packed key and the mixing hash.

#include <gtest/gtest.h>

#include <bit>
#include <cstdint>
#include <functional>
#include <limits>
#include <random>
#include <set>

#include "rescuemap/core/voxel_key.hpp"

namespace rescuemap {
namespace {

TEST(VoxelKey, CoordIsFloorAndSaturates) {
  EXPECT_EQ(voxel_coord(0.25, 10.0), 2);
  EXPECT_EQ(voxel_coord(-0.05, 10.0), -1);  // floor, not truncation
  EXPECT_EQ(voxel_coord(-0.1, 10.0), -1);
  const std::int64_t big = std::int64_t{1} << 62;
  EXPECT_EQ(voxel_coord(1e300, 1.0), big);   // no out-of-range conversion
  EXPECT_EQ(voxel_coord(-1e300, 1.0), -big);
  EXPECT_EQ(voxel_coord(std::numeric_limits<double>::max(), 1e4), big);
}

TEST(VoxelKey, PackIsExactInsideTheRangeAndWrapsOutside) {
  std::set<std::uint64_t> keys;
  const std::int64_t edge = kVoxelPackLimit - 1;
  for (std::int64_t x : {-edge, -2L, -1L, 0L, 1L, edge})
    for (std::int64_t y : {-edge, -1L, 0L, 1L, edge})
      for (std::int64_t z : {-edge, -1L, 0L, 1L, edge}) {
        ASSERT_TRUE(voxel_packable(x, y, z));
        const std::uint64_t k = pack_voxel(x, y, z);
        EXPECT_EQ(k >> 63, 0U);
        keys.insert(k);
      }
  EXPECT_EQ(keys.size(), 6U * 5U * 5U);  // no two cells share a key
  EXPECT_FALSE(voxel_packable(kVoxelPackLimit, 0, 0));
  EXPECT_FALSE(voxel_packable(0, 0, -kVoxelPackLimit));
  // Outside the range the key wraps modulo 2^21 per axis (what callers must handle).
  EXPECT_EQ(pack_voxel(3, 0, 0), pack_voxel(3 + (std::int64_t{1} << 21), 0, 0));
}

// Distinct home slots of `n` cells along one axis in a table of `cap` slots,
// the slot being the low bits of hash(pack(cell)).
std::size_t distinct_slots(const std::function<std::uint64_t(std::uint64_t)>& hash, int axis, std::size_t n,
                           std::size_t cap) {
  std::set<std::uint64_t> slots;
  for (std::int64_t i = 0; i < static_cast<std::int64_t>(n); ++i) {
    const std::int64_t c[3] = {axis == 0 ? i : 5, axis == 1 ? i : -7, axis == 2 ? i : 11};
    slots.insert(hash(pack_voxel(c[0], c[1], c[2])) & (cap - 1));
  }
  return slots.size();
}

// A column of cells (a wall, a pole) must spread over the table along every
// axis and at every table size. n = cap keys: a random hash fills ~63 %.
TEST(VoxelKey, HashSpreadsEveryAxisAtEveryTableSize) {
  for (std::size_t cap = 64; cap <= 4096; cap *= 4)
    for (int axis = 0; axis < 3; ++axis)
      EXPECT_GT(distinct_slots(mix_hash, axis, cap, cap), cap / 2) << "cap " << cap << " axis " << axis;
}

// The same check catches the hash the incremental index had (bits 32+ of a
// Fibonacci product): with z packed high, a z column had one home below 2^10 slots.
TEST(VoxelKey, TheCheckAboveFailsTheFibonacciHighBits) {
  auto fibonacci_high = [](std::uint64_t k) { return (k * 0x9E3779B97F4A7C15ULL) >> 32; };
  EXPECT_EQ(distinct_slots(fibonacci_high, 2, 1024, 1024), 1U);
  EXPECT_GT(distinct_slots(mix_hash, 2, 1024, 1024), 512U);
}

// Avalanche: flipping one key bit flips about half of the hash bits, for every bit.
TEST(VoxelKey, HashAvalanches) {
  std::mt19937_64 rng(3);
  for (int bit = 0; bit < 63; ++bit) {
    double flips = 0;
    const int trials = 400;
    for (int t = 0; t < trials; ++t) {
      const std::uint64_t k = rng() >> 1;
      flips += std::popcount(mix_hash(k) ^ mix_hash(k ^ (std::uint64_t{1} << bit)));
    }
    const double mean = flips / trials;
    EXPECT_GT(mean, 28.0) << "bit " << bit;
    EXPECT_LT(mean, 36.0) << "bit " << bit;
  }
}

TEST(VoxelKey, CoordHashTableKeepsFarCellsApart) {
  const std::int64_t wrap = std::int64_t{1} << 21;
  const VoxelCoord a{1, 2, 3}, b{1 + wrap, 2, 3};
  EXPECT_EQ(pack_voxel(a.x, a.y, a.z), pack_voxel(b.x, b.y, b.z));  // same key ...
  EXPECT_FALSE(a == b);                                               // ... different cells
  EXPECT_EQ(VoxelCoordHash{}(a), VoxelCoordHash{}(VoxelCoord{1, 2, 3}));
}

}  // namespace
}  // namespace rescuemap
