#include "rescuemap/sensor/mount.hpp"

#include <cmath>

#include "rescuemap/core/error.hpp"
#include "rescuemap/sensor/sensor_schema.hpp"

namespace rescuemap {

void MountParams::validate() const {
  config::check(mount_schema(), *this, "mount.");  // offsets within 2 m, angles (sensor_schema.hpp)
}

Transform MountParams::T_robot_scanner(double tilt_rad) const {
  Transform Ry = Transform::Identity();
  Ry.linear() = Eigen::AngleAxisd(tilt_rad, Eigen::Vector3d::UnitY()).toRotationMatrix();
  return to_transform(tilt_in_robot) * Ry * to_transform(scanner_in_tilt);
}

}  // namespace rescuemap
