#pragma once
// The mapper: turns a sequence of 3D scans with rough (odometry) poses into one
// consistent map, with the strategy chosen in MapperParams (SYSTEM.md §5).
//
// For scan i the initial guess is its odometry step applied on top of the last
// registered pose, as 3DTK does: T_map_i⁰ = T_map_{i-1} · T_odom_{i-1}⁻¹ · T_odom_i.
// The first scan defines the map frame's placement: T_map_0 = T_odom_0.
//
// PINNED API (the live server codes against it): add members, do not change these.

#include <cstddef>
#include <cstdint>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "rescuemap/core/point_cloud.hpp"
#include "rescuemap/core/transform.hpp"
#include "rescuemap/mapping/mapper_params.hpp"
#include "rescuemap/mapping/scan_graph.hpp"

namespace rescuemap {

struct ScanInput {
  PointCloud cloud;                                  // in the scan frame, metres
  Transform T_odom_scan = Transform::Identity();     // odometry (initial) pose
  double stamp = 0.0;                                // s, or the scan index when the input has none
};

struct ScanReport {
  int index = 0;
  bool accepted = true;          // merged into the map
  std::string reason;            // why not (empty when accepted)
  int iterations = 0;            // ICP iterations (0 for odometry / the first scan)
  double rmse = 0.0;             // m, ICP RMSE over the last iteration's pairs
  double inlier_ratio = 0.0;     // correspondence share (inliers / reduced scan points)
  double time_ms = 0.0;          // wall time of add_scan for this scan
  std::size_t points = 0;        // points of the scan as given
  Transform T_map_scan = Transform::Identity();  // pose when the scan was added (pose(i) is the current one)
  // Added beyond the pinned fields:
  std::size_t reduced_points = 0;  // after the voxel reduction (what ICP saw)
  bool converged = true;           // ICP met its epsilon before max_iterations
  double stamp = 0.0;
};

class Mapper {
 public:
  explicit Mapper(MapperParams params);  // validates
  ~Mapper();
  Mapper(Mapper&&) noexcept;
  Mapper& operator=(Mapper&&) noexcept;

  // Registers and merges one scan; returns its report (valid until the next add_scan).
  const ScanReport& add_scan(ScanInput scan);
  // End of the sequence: pairwise-iterated refines the chain here. Idempotent.
  void finish();

  std::size_t num_scans() const;
  const std::vector<ScanReport>& reports() const;
  Transform pose(int index) const;                // current T_map_scan
  const PointCloud& scan_cloud(int index) const;  // the scan's points in its own frame, as given to add_scan
  std::span<const Point3f> map_points() const;    // metascan / sparse point map, map frame
  std::uint64_t pose_version() const;             // bumps whenever an EARLIER scan's pose changes
  const ScanGraph& graph() const;

  // Added beyond the pinned API:
  const MapperParams& params() const;
  double stamp(int index) const;
  const Transform& odometry(int index) const;     // T_odom_scan as given
  int passes() const;                             // pairwise-iterated passes run in finish()

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace rescuemap
