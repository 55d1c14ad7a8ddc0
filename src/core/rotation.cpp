#include "rescuemap/core/rotation.hpp"

#include <algorithm>
#include <cmath>

namespace rescuemap {

namespace {
Eigen::Matrix3d rx(double a) { return Eigen::AngleAxisd(a, Eigen::Vector3d::UnitX()).toRotationMatrix(); }
Eigen::Matrix3d ry(double a) { return Eigen::AngleAxisd(a, Eigen::Vector3d::UnitY()).toRotationMatrix(); }
Eigen::Matrix3d rz(double a) { return Eigen::AngleAxisd(a, Eigen::Vector3d::UnitZ()).toRotationMatrix(); }
}  // namespace

Eigen::Matrix3d rotation_from_euler_xyz(const Eigen::Vector3d& a) { return rx(a.x()) * ry(a.y()) * rz(a.z()); }

Eigen::Vector3d euler_xyz_from_rotation(const Eigen::Matrix3d& R) {
  // R = Rx(a)·Ry(b)·Rz(c) has R(0,2) = sin b, R(0,0) = cos b cos c, R(0,1) = -cos b sin c,
  // R(1,2) = -sin a cos b, R(2,2) = cos a cos b.
  const double sb = std::clamp(R(0, 2), -1.0, 1.0);
  const double b = std::asin(sb);
  if (std::abs(sb) > 1.0 - 1e-12) {
    // Gimbal lock: only a ± c is determined; put it all into a (c = 0).
    // Then R = Rx(a)·Ry(±pi/2), whose (2,1) = sin a and (1,1) = cos a.
    return {std::atan2(R(2, 1), R(1, 1)), b, 0.0};
  }
  return {std::atan2(-R(1, 2), R(2, 2)), b, std::atan2(-R(0, 1), R(0, 0))};
}

Eigen::Matrix3d rotation_from_rpy(double roll, double pitch, double yaw) { return rz(yaw) * ry(pitch) * rx(roll); }

Eigen::Vector3d rpy_from_rotation(const Eigen::Matrix3d& R) {
  // R = Rz(y)·Ry(p)·Rx(r): R(2,0) = -sin p, R(2,1) = cos p sin r, R(2,2) = cos p cos r,
  // R(1,0) = sin y cos p, R(0,0) = cos y cos p.
  const double sp = std::clamp(-R(2, 0), -1.0, 1.0);
  const double p = std::asin(sp);
  if (std::abs(sp) > 1.0 - 1e-12) return {0.0, p, std::atan2(-R(0, 1), R(1, 1))};
  return {std::atan2(R(2, 1), R(2, 2)), p, std::atan2(R(1, 0), R(0, 0))};
}

Eigen::Quaterniond quaternion_from_rotation(const Eigen::Matrix3d& R) {
  Eigen::Quaterniond q(R);
  q.normalize();
  if (q.w() < 0) q.coeffs() *= -1.0;
  return q;
}

Eigen::Matrix3d rotation_from_quaternion(const Eigen::Quaterniond& q) { return q.normalized().toRotationMatrix(); }

Eigen::Vector3d rotation_vector_from_rotation(const Eigen::Matrix3d& R) {
  const Eigen::AngleAxisd aa(quaternion_from_rotation(R));
  return aa.axis() * aa.angle();
}

Eigen::Matrix3d rotation_from_rotation_vector(const Eigen::Vector3d& v) {
  const double angle = v.norm();
  if (angle < 1e-300) return Eigen::Matrix3d::Identity();
  return Eigen::AngleAxisd(angle, v / angle).toRotationMatrix();
}

Eigen::Matrix3d skew(const Eigen::Vector3d& v) {
  Eigen::Matrix3d S;
  S << 0, -v.z(), v.y(), v.z(), 0, -v.x(), -v.y(), v.x(), 0;
  return S;
}

}  // namespace rescuemap
