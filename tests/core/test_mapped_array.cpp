#include <cstdint>
#include <vector>

#include <gtest/gtest.h>

#include "rescuemap/core/mapped_array.hpp"

namespace rescuemap {
namespace {

TEST(MappedArray, GrowsWithoutLosingElementsAndCopiesAreIndependent) {
  MappedArray<std::uint32_t> a;
  for (std::uint32_t i = 0; i < 3'000'000; ++i) a.push_back(i * 7u);
  ASSERT_EQ(a.size(), 3'000'000u);
  for (std::uint32_t i = 0; i < 3'000'000; i += 997) ASSERT_EQ(a[i], i * 7u);
  MappedArray<std::uint32_t> b = a;
  a.clear();
  a.push_back(1);
  EXPECT_EQ(b.size(), 3'000'000u);
  EXPECT_EQ(b[2'999'999], 2'999'999u * 7u);
  EXPECT_EQ(a[0], 1u);
  MappedArray<std::uint64_t> z;
  z.assign_zeroed(1 << 20);
  EXPECT_EQ(z[0], 0u);
  EXPECT_EQ(z[(1 << 20) - 1], 0u);
  z[5] = 9;
  z.reset_zeroed(16);
  EXPECT_EQ(z.size(), 16u);
  EXPECT_EQ(z[5], 0u);
}

TEST(MappedArray, AppendGrowsGeometricallyAndAssignReplaces) {
  MappedArray<std::uint32_t> a;
  std::vector<std::uint32_t> batch(100'000);
  for (std::uint32_t k = 0; k < 30; ++k) {  // 3M elements in batches: several remaps past 2 MiB
    for (std::uint32_t i = 0; i < batch.size(); ++i) batch[i] = k * 1'000'000u + i;
    a.append(batch.data(), batch.size());
  }
  ASSERT_EQ(a.size(), 3'000'000u);
  for (std::uint32_t k = 0; k < 30; ++k)
    for (std::uint32_t i = 0; i < batch.size(); i += 9973) ASSERT_EQ(a[k * 100'000u + i], k * 1'000'000u + i);
  a.append(batch.data(), 0);
  EXPECT_EQ(a.size(), 3'000'000u);
  a.assign(1000, 7u);
  ASSERT_EQ(a.size(), 1000u);
  EXPECT_EQ(a[0], 7u);
  EXPECT_EQ(a[999], 7u);
  a.assign(5'000'000, 3u);  // larger than the mapping: grows, every element set
  ASSERT_EQ(a.size(), 5'000'000u);
  EXPECT_EQ(a[4'999'999], 3u);
  EXPECT_EQ(a[2'500'000], 3u);
}

}  // namespace
}  // namespace rescuemap
