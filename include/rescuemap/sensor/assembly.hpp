#pragma once
// 3D scan assembly: from timestamped 2D scans, timestamped actuator angles and
// the mounting to one 3D point cloud in the robot frame. This is what a real
// robot's driver calls; the simulator only produces its inputs.
//
// For beam j of a scan stamped t the beam time is t_j = t + j·time_increment; the
// tilt at t_j is the actuator reading linearly interpolated at t_j + latency
// (readings describe the past), and the point is
//   p_robot = T_robot_tilt · Ry(θ(t_j)) · T_tilt_scanner · r·(cos a_j, sin a_j, 0).

#include <cstddef>
#include <span>

#include "rescuemap/core/point_cloud.hpp"
#include "rescuemap/sensor/laser_scanner.hpp"
#include "rescuemap/sensor/mount.hpp"
#include "rescuemap/sensor/tilt_actuator.hpp"

namespace rescuemap {

struct AssemblyParams {
  double actuator_latency_s = 0.0;  // s, added to beam times before interpolating the tilt; [0, 1]
  // Beams whose (latency-corrected) time lies further than this outside the
  // span of actuator readings are dropped instead of extrapolated. [0, 1] s.
  double max_extrapolation_s = 0.05;
  bool keep_intensity = false;  // if true, cloud.intensity holds the 2D scan index (for colouring)

  void validate() const;
};

struct AssemblyResult {
  PointCloud cloud;                  // robot frame, metres
  std::size_t beams = 0;             // beams looked at
  std::size_t invalid = 0;           // dropped: reading outside [range_min, range_max] (no return, dropout)
  std::size_t outside_actuator = 0;  // dropped: no actuator reading near the beam time
};

// Throws InvalidArgument if a scan has a ranges.size() != geometry.num_beams,
// the actuator readings are fewer than 2 or not strictly increasing in time.
AssemblyResult assemble_scan(std::span<const Scan2D> scans, const ScanGeometry& geometry,
                             std::span<const ActuatorSample> tilt, const MountParams& mount,
                             const AssemblyParams& params = {});

}  // namespace rescuemap
