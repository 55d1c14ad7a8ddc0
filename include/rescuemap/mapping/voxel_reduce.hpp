#pragma once
// Voxel-grid reduction of a scan before matching: space is cut into cubes of
// edge `size`, and each occupied cube keeps one point (the centroid of its
// points, or the first point that fell into it). Thins dense near-field returns
// so ICP cost tracks the scene, not the sensor's sampling density.

#include <string>

#include "rescuemap/core/point_cloud.hpp"

namespace rescuemap {

enum class VoxelMode { kCentroid, kFirst };  // names: "centroid", "first"

struct VoxelParams {
  double size = 0.0;                     // m, cube edge; 0 = off (the cloud is returned unchanged)
  VoxelMode mode = VoxelMode::kCentroid;
  void validate() const;                 // size in [0, 100]
};

VoxelMode voxel_mode_from_name(const std::string& name);
std::string voxel_mode_name(VoxelMode mode);

// Output order: cells in order of their first point (deterministic; keeps the
// scan-line order of laser data). Intensities are averaged / taken alongside;
// normals are dropped (they would not be unit length after averaging).
PointCloud voxel_reduce(const PointCloud& cloud, const VoxelParams& params);

}  // namespace rescuemap
