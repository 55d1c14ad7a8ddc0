#pragma once
// Everything the robot records at one stop, before 3D assembly: the input of
// the thesis's mapping3DPlayback profile (SYSTEM.md §7). io/raw_log.hpp stores
// a sequence of these in a file.

#include <vector>

#include "rescuemap/core/transform.hpp"
#include "rescuemap/sensor/assembly.hpp"
#include "rescuemap/sensor/laser_scanner.hpp"
#include "rescuemap/sensor/mount.hpp"
#include "rescuemap/sensor/tilt_actuator.hpp"

namespace rescuemap {

// Planar wheel odometry (Pioneer ARIA): position and heading in the odometry frame.
struct Odometry2D {
  double x = 0.0, y = 0.0;  // m
  double yaw = 0.0;         // rad
};

// IMU attitude: roll and pitch (rad); the IMU's yaw is not used (SYSTEM.md §2).
struct ImuAttitude {
  double roll = 0.0, pitch = 0.0;
};

struct RawStop {
  int index = 0;
  double stamp = 0.0;  // s, when the stop's 3D scan started
  Odometry2D odometry;
  ImuAttitude imu;
  ScanGeometry geometry;
  MountParams mount;
  double actuator_latency_s = 0.0;  // calibrated latency of the actuator readings
  std::vector<ActuatorSample> tilt;
  std::vector<Scan2D> scans;
};

// The pose guess as Robbie made it: x, y, yaw from odometry, roll and pitch
// from the IMU, z = 0 (nothing measures it).
Transform T_odom_robot(const RawStop& stop);

// 3D assembly of one stop with its own geometry, mount and latency.
AssemblyResult assemble_stop(const RawStop& stop, double max_extrapolation_s = 0.05);

}  // namespace rescuemap
