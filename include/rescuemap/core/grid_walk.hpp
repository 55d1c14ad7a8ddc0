#pragma once
// The cells of a regular grid a straight segment passes through, in order
// (Amanatides & Woo, "A fast voxel traversal algorithm for ray tracing",
// Eurographics 1987): the beam walks of the dynamic-point removal (3D voxels)
// and of the elevation map's free-space ceilings (2D cells) share it.

#include <array>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <limits>

#include <Eigen/Core>

#include "rescuemap/core/voxel_key.hpp"

namespace rescuemap {

// Calls visit(cell, t_in, t_out) for each cell of edge 1 / inv that the segment
// a -> b passes, from a's cell to b's; cell holds the integer coordinates
// (voxel_coord), [t_in, t_out] is the part of the segment inside the cell as
// fractions of its length (0 at a, 1 at b). a and b must be finite.
template <int N, typename Visit>
void walk_grid(const Eigen::Matrix<double, N, 1>& a, const Eigen::Matrix<double, N, 1>& b, double inv, Visit&& visit) {
  std::array<std::int64_t, N> c{}, end{}, step{};
  std::array<double, N> t_max{}, t_delta{};
  const Eigen::Matrix<double, N, 1> d = b - a;
  std::int64_t left = 0;
  for (int k = 0; k < N; ++k) {
    c[k] = voxel_coord(a[k], inv);
    end[k] = voxel_coord(b[k], inv);
    step[k] = d[k] > 0 ? 1 : (d[k] < 0 ? -1 : 0);
    if (step[k] == 0) {
      t_max[k] = t_delta[k] = std::numeric_limits<double>::infinity();
    } else {
      const double boundary = (static_cast<double>(c[k]) + (step[k] > 0 ? 1.0 : 0.0)) / inv;
      t_max[k] = (boundary - a[k]) / d[k];
      t_delta[k] = 1.0 / (inv * std::abs(d[k]));
    }
    // A segment crosses at most Σ|Δcell| cell faces; the bound also stops the walk
    // where rounding would step past b's cell.
    left += std::abs(end[k] - c[k]);
  }
  double t_in = 0.0;
  while (left-- > 0) {
    int k = 0;
    for (int m = 1; m < N; ++m)
      if (t_max[m] < t_max[k]) k = m;
    const double t_out = std::min(1.0, t_max[k]);
    visit(c, t_in, t_out);
    t_in = t_out;
    c[k] += step[k];
    t_max[k] += t_delta[k];
  }
  visit(c, t_in, 1.0);
}

}  // namespace rescuemap
