#include "rescuemap/mapping/voxel_reduce.hpp"

#include <cmath>
#include <cstdint>
#include <unordered_map>

#include "rescuemap/core/error.hpp"

namespace rescuemap {

void VoxelParams::validate() const { require_in_range("voxel.size", size, 0.0, 100.0); }

VoxelMode voxel_mode_from_name(const std::string& name) {
  if (name == "centroid") return VoxelMode::kCentroid;
  if (name == "first") return VoxelMode::kFirst;
  throw InvalidArgument("voxel.mode = '" + name + "' is not one of: centroid, first");
}

std::string voxel_mode_name(VoxelMode mode) { return mode == VoxelMode::kFirst ? "first" : "centroid"; }

namespace {
struct CellKeyHash {
  std::size_t operator()(std::uint64_t k) const { return static_cast<std::size_t>(k * 0x9E3779B97F4A7C15ull >> 7); }
};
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
  std::unordered_map<std::uint64_t, Acc, CellKeyHash> cells;
  cells.reserve(cloud.size() / 2 + 16);
  std::vector<std::uint64_t> order;  // cell keys in order of first point
  for (std::size_t i = 0; i < cloud.size(); ++i) {
    const Point3f& p = cloud.points[i];
    if (!p.allFinite()) continue;
    // 21 bits per axis (offset 2^20): ±1e6 cells, ±10 km at 1 cm voxels. Beyond that keys alias,
    // which merges far-apart cells but never crashes; scans are far smaller.
    auto c = [&](float v) {
      return static_cast<std::uint64_t>(static_cast<std::int64_t>(std::floor(v * inv)) + (1 << 20)) & 0x1FFFFFull;
    };
    const std::uint64_t key = c(p.x()) | (c(p.y()) << 21) | (c(p.z()) << 42);
    auto [it, inserted] = cells.try_emplace(key);
    Acc& a = it->second;
    if (inserted) {
      a.slot = static_cast<std::uint32_t>(order.size());
      order.push_back(key);
    }
    if (params.mode == VoxelMode::kFirst && a.count > 0) continue;
    ++a.count;
    a.sum += p.cast<double>();
    if (with_intensity) a.intensity += cloud.intensity[i];
  }
  PointCloud out;
  out.points.assign(order.size(), Point3f::Zero());
  if (with_intensity) out.intensity.assign(order.size(), 0.0f);
  for (const auto& [key, a] : cells) {
    out.points[a.slot] = (a.sum / static_cast<double>(a.count)).cast<float>();
    if (with_intensity) out.intensity[a.slot] = static_cast<float>(a.intensity / a.count);
  }
  return out;
}

}  // namespace rescuemap
