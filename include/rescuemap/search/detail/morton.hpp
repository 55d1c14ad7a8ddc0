#pragma once
// Morton (z-order) visiting order for query batches (internal header): queries
// close in space get consecutive positions, so their tree paths share cache
// lines and the previous answer is a good starting bound.

#include <algorithm>
#include <cstdint>
#include <numeric>
#include <span>
#include <vector>

#include "rescuemap/core/point_cloud.hpp"

namespace rescuemap::detail {

inline std::uint64_t spread_bits_21(std::uint64_t v) {
  v &= 0x1fffff;
  v = (v | v << 32) & 0x1f00000000ffffULL;
  v = (v | v << 16) & 0x1f0000ff0000ffULL;
  v = (v | v << 8) & 0x100f00f00f00f00fULL;
  v = (v | v << 4) & 0x10c30c30c30c30c3ULL;
  v = (v | v << 2) & 0x1249249249249249ULL;
  return v;
}

// The permutation that sorts `points` by their 63-bit Morton key within their box.
inline std::vector<std::uint32_t> morton_order(std::span<const Point3f> points) {
  Eigen::Vector3f lo = Eigen::Vector3f::Constant(std::numeric_limits<float>::infinity());
  Eigen::Vector3f hi = -lo;
  for (const Point3f& p : points) {
    lo = lo.cwiseMin(p);
    hi = hi.cwiseMax(p);
  }
  const Eigen::Vector3f extent = (hi - lo).cwiseMax(1e-12F);
  std::vector<std::pair<std::uint64_t, std::uint32_t>> keyed(points.size());
  for (std::size_t i = 0; i < points.size(); ++i) {
    std::uint64_t key = 0;
    for (int d = 0; d < 3; ++d) {
      const float t = (points[i][d] - lo[d]) / extent[d];
      const auto cell = static_cast<std::uint64_t>(std::clamp(t, 0.0F, 1.0F) * 2097151.0F);
      key |= spread_bits_21(cell) << d;
    }
    keyed[i] = {key, static_cast<std::uint32_t>(i)};
  }
  std::sort(keyed.begin(), keyed.end());
  std::vector<std::uint32_t> order(points.size());
  for (std::size_t i = 0; i < keyed.size(); ++i) order[i] = keyed[i].second;
  return order;
}

}  // namespace rescuemap::detail
