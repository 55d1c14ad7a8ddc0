#pragma once
// Synthetic terrain for the terrain tests: one exact point per cell centre of
// a height function, so the expected slopes and steps follow from geometry.

#include <cmath>
#include <functional>
#include <vector>

#include "rescuemap/core/point_cloud.hpp"

namespace rescuemap::testing {

// Points at the cell centres of the n × n cells of size c from (0, 0), z = f(x, y).
inline std::vector<Point3f> surface_points(int n, double c, const std::function<double(double, double)>& f) {
  std::vector<Point3f> pts;
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < n; ++i) {
      const double x = (i + 0.5) * c, y = (j + 0.5) * c;
      pts.emplace_back(static_cast<float>(x), static_cast<float>(y), static_cast<float>(f(x, y)));
    }
  return pts;
}

inline constexpr double kPi = 3.14159265358979323846;

}  // namespace rescuemap::testing
