#include "rescuemap/terrain/stand_footprint.hpp"

#include <cmath>
#include <unordered_set>
#include <vector>

#include "rescuemap/core/error.hpp"
#include "rescuemap/core/voxel_key.hpp"

namespace rescuemap {

std::size_t fill_stand_footprints(ElevationMap& map, std::span<const Transform> T_map_base, double radius) {
  require_in_range("stand footprint radius", radius, 0.0, 10.0);
  if (radius == 0.0) return 0;
  const double cell = map.params().cell_size;
  const double inv = 1.0 / cell;
  // Samples every half cell, so each cell under the disc gets about four points
  // (enough for the layer rule's min_top_points); only cells empty before any fill.
  const double step = 0.5 * cell;
  const int n = static_cast<int>(std::ceil(radius / step));
  std::vector<Point3f> fill;
  std::unordered_set<std::uint64_t> filled;
  for (const Transform& T : T_map_base) {
    if (!T.matrix().allFinite()) continue;
    for (int i = -n; i <= n; ++i)
      for (int j = -n; j <= n; ++j) {
        const double x = i * step, y = j * step;
        if (x * x + y * y > radius * radius) continue;
        const Eigen::Vector3d p = T * Eigen::Vector3d(x, y, 0.0);
        if (map.cell_at(p.x(), p.y()) != nullptr) continue;  // seen by a scan, or filled by an earlier call
        fill.push_back(p.cast<float>());
        filled.insert(pack_voxel(voxel_coord(p.x(), inv), voxel_coord(p.y(), inv), 0));
      }
  }
  map.insert_fill(fill);
  return filled.size();
}

}  // namespace rescuemap
