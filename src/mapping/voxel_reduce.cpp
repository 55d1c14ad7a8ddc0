#include "rescuemap/mapping/voxel_reduce.hpp"

#include <cmath>
#include <cstdint>
#include <unordered_map>

#include "rescuemap/core/error.hpp"
#include "rescuemap/core/voxel_key.hpp"
#include "rescuemap/mapping/mapper_schema.hpp"

namespace rescuemap {

void VoxelParams::validate() const { config::check(voxel_schema(), *this, "voxel."); }

VoxelMode voxel_mode_from_name(const std::string& name) {
  if (name == "centroid") return VoxelMode::kCentroid;
  if (name == "first") return VoxelMode::kFirst;
  throw InvalidArgument("voxel.mode = '" + name + "' is not one of: centroid, first");
}

std::string voxel_mode_name(VoxelMode mode) { return mode == VoxelMode::kFirst ? "first" : "centroid"; }

namespace {
struct Acc {
  std::uint32_t slot = 0;  // output position
  std::uint32_t count = 0;
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  double intensity = 0.0;
};
}  // namespace

PointCloud voxel_reduce(const PointCloud& cloud, const VoxelParams& params) {
  params.validate();
  cloud.check_consistent();
  if (params.size == 0.0) return cloud;
  const double inv = 1.0 / params.size;
  const bool with_intensity = cloud.has_intensity();
  // Keyed on the cell coordinates themselves: cells any distance apart stay
  // apart (a packed 63-bit key would merge cells 2^21 cells apart, 21 km at 1 cm).
  std::unordered_map<VoxelCoord, Acc, VoxelCoordHash> cells;
  cells.reserve(cloud.size() / 2 + 16);
  std::uint32_t n_cells = 0;  // output slots, in order of each cell's first point
  for (std::size_t i = 0; i < cloud.size(); ++i) {
    const Point3f& p = cloud.points[i];
    if (!p.allFinite()) continue;
    const VoxelCoord key{voxel_coord(p.x(), inv), voxel_coord(p.y(), inv), voxel_coord(p.z(), inv)};
    auto [it, inserted] = cells.try_emplace(key);
    Acc& a = it->second;
    if (inserted) a.slot = n_cells++;
    if (params.mode == VoxelMode::kFirst && a.count > 0) continue;
    ++a.count;
    a.sum += p.cast<double>();
    if (with_intensity) a.intensity += cloud.intensity[i];
  }
  PointCloud out;
  out.points.assign(n_cells, Point3f::Zero());
  if (with_intensity) out.intensity.assign(n_cells, 0.0f);
  for (const auto& [key, a] : cells) {
    out.points[a.slot] = (a.sum / static_cast<double>(a.count)).cast<float>();
    if (with_intensity) out.intensity[a.slot] = static_cast<float>(a.intensity / a.count);
  }
  return out;
}

}  // namespace rescuemap
