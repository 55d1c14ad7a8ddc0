#include <cstdint>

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

}  // namespace
}  // namespace rescuemap
