#pragma once
// The median of a set of distances, shared by the eval layer's figures (private header).

#include <algorithm>
#include <cstddef>
#include <limits>
#include <vector>

namespace rescuemap::detail {

// Median (mean of the two middle values for an even count); NaN for an empty set.
inline double median_of(std::vector<double> v) {
  if (v.empty()) return std::numeric_limits<double>::quiet_NaN();
  const std::size_t mid = v.size() / 2;
  std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(mid), v.end());
  double m = v[mid];
  if (v.size() % 2 == 0) m = 0.5 * (m + *std::max_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(mid)));
  return m;
}

}  // namespace rescuemap::detail
