#include "rescuemap/sensor/mount.hpp"

#include <cmath>
#include <numbers>

#include "rescuemap/core/error.hpp"

namespace rescuemap {

namespace {
constexpr double kPi = std::numbers::pi;
void check_pose(const char* name, const Pose6& p) {
  const std::string n(name);
  require_in_range((n + ".x").c_str(), p.x, -2.0, 2.0);
  require_in_range((n + ".y").c_str(), p.y, -2.0, 2.0);
  require_in_range((n + ".z").c_str(), p.z, -2.0, 2.0);
  require_in_range((n + ".roll").c_str(), p.roll, -kPi, kPi);
  require_in_range((n + ".pitch").c_str(), p.pitch, -kPi / 2, kPi / 2);
  require_in_range((n + ".yaw").c_str(), p.yaw, -kPi, kPi);
}
}  // namespace

void MountParams::validate() const {
  check_pose("mount.tilt_in_robot", tilt_in_robot);
  check_pose("mount.scanner_in_tilt", scanner_in_tilt);
}

Transform MountParams::T_robot_scanner(double tilt_rad) const {
  Transform Ry = Transform::Identity();
  Ry.linear() = Eigen::AngleAxisd(tilt_rad, Eigen::Vector3d::UnitY()).toRotationMatrix();
  return to_transform(tilt_in_robot) * Ry * to_transform(scanner_in_tilt);
}

}  // namespace rescuemap
