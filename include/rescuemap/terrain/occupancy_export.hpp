#pragma once
// A 3D occupancy map for planners, written as an OctoMap (Hornung, Wurm,
// Bennewitz, Stachniss & Burgard, "OctoMap: an efficient probabilistic 3D
// mapping framework based on octrees", Autonomous Robots 2013; Debian's
// liboctomap): each scan is inserted with its sensor origin, so the cells along
// every beam become free and the end cells occupied (OcTree::insertPointCloud,
// log-odds update with clamping). The OctoMap types stay inside the .cpp.

#include <cstddef>
#include <filesystem>
#include <memory>
#include <span>

#include <Eigen/Core>

#include "rescuemap/core/point_cloud.hpp"

namespace rescuemap {

struct OccupancyMapParams {
  double resolution = 0.05;      // m, leaf size of the octree, [0.005, 10]
  double max_range = 0.0;        // m, beams are cut (end not occupied) beyond this; 0 = no limit, [0, 1e5]
  double prob_hit = 0.7;         // occupancy probability of a beam end, (0.5, 1)
  double prob_miss = 0.4;        // of a cell a beam passes, (0, 0.5)

  void validate() const;
};

struct OccupancySummary {
  std::size_t leaves = 0;
  std::size_t occupied_leaves = 0;
  std::size_t free_leaves = 0;
  std::size_t scans = 0;
  std::size_t points = 0;
  double volume_occupied_m3 = 0.0;
  double volume_free_m3 = 0.0;
};

class OccupancyMap {
 public:
  explicit OccupancyMap(OccupancyMapParams params = {});  // validates
  ~OccupancyMap();
  OccupancyMap(OccupancyMap&&) noexcept;
  OccupancyMap& operator=(OccupancyMap&&) noexcept;

  // Points in the map frame, measured from sensor_origin (map frame): free space
  // by ray casting from the origin to every point, the end points occupied.
  void insert_scan(std::span<const Point3f> points_map, const Eigen::Vector3d& sensor_origin);
  // Points without origins (a map cloud): only occupied cells, no free space.
  void insert_points(std::span<const Point3f> points_map);

  OccupancySummary summary() const;
  // Occupancy probability at p: NaN where the octree knows nothing.
  double occupancy(const Eigen::Vector3d& p) const;
  // .bt: the maximum-likelihood binary tree (free / occupied bits);
  // .ot: the full tree with log-odds. Throws std::runtime_error naming the file.
  void write_binary(const std::filesystem::path& path) const;
  void write_full(const std::filesystem::path& path) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace rescuemap
