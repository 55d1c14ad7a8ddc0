#include "rescuemap/sensor/raw_stop.hpp"

#include "rescuemap/core/rotation.hpp"

namespace rescuemap {

Transform T_odom_robot(const RawStop& stop) {
  return make_transform(rotation_from_rpy(stop.imu.roll, stop.imu.pitch, stop.odometry.yaw),
                        Eigen::Vector3d(stop.odometry.x, stop.odometry.y, 0.0));
}

AssemblyResult assemble_stop(const RawStop& stop, double max_extrapolation_s) {
  AssemblyParams p;
  p.actuator_latency_s = stop.actuator_latency_s;
  p.max_extrapolation_s = max_extrapolation_s;
  return assemble_scan(stop.scans, stop.geometry, stop.tilt, stop.mount, p);
}

}  // namespace rescuemap
