#pragma once
// The one squared-distance formula every backend reports.
//
// Why a function of its own: with -march=native GCC contracts x*x + y*y + z*z
// into FMAs differently depending on the surrounding code (scalar, vectorised,
// inlined), so two backends could report distances that differ in the last bit
// for the same pair of points. Spelling the FMAs out makes the result identical
// everywhere (hardware FMA and the libm fallback are both correctly rounded), so
// tests can compare distances with ==. Peers that compute distances their own
// way (nanoflann, ANN in double, FLANN) choose with their formula and report
// this one.

#include <cmath>
#include <limits>

#include "rescuemap/core/point_cloud.hpp"

namespace rescuemap {

inline float squared_distance(float ax, float ay, float az, float bx, float by, float bz) {
  const float dx = ax - bx;
  const float dy = ay - by;
  const float dz = az - bz;
  return std::fma(dz, dz, std::fma(dy, dy, dx * dx));
}

inline float squared_distance(const Point3f& a, const Point3f& b) {
  return squared_distance(a.x(), a.y(), a.z(), b.x(), b.y(), b.z());
}

// max_dist (m) -> the squared bound used in comparisons "d² <= limit".
inline float squared_limit(float max_dist) {
  return std::isinf(max_dist) ? std::numeric_limits<float>::infinity() : max_dist * max_dist;
}

}  // namespace rescuemap
