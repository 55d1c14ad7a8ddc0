#pragma once
// Where the nodding scanner sits on the robot: the tilt axis frame relative to
// the robot frame, and the scanner frame relative to the tilt frame at tilt 0.
// T_robot_scanner(θ) = T_robot_tilt · Ry(θ) · T_tilt_scanner.
//
// Robot frame: origin on the ground between the wheels, x forward, y left, z up.

#include "rescuemap/core/transform.hpp"
#include "rescuemap/sensor/pose6.hpp"

namespace rescuemap {

struct MountParams {
  Pose6 tilt_in_robot{0.15, 0.0, 0.40, 0.0, 0.0, 0.0};   // T_robot_tilt
  Pose6 scanner_in_tilt{0.02, 0.0, 0.05, 0.0, 0.0, 0.0};  // T_tilt_scanner: the scanner sits above the axis

  void validate() const;  // finite numbers, offsets within 2 m
  Transform T_robot_scanner(double tilt_rad) const;
};

}  // namespace rescuemap
