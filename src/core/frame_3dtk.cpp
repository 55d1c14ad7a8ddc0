#include "rescuemap/core/frame_3dtk.hpp"

#include <numbers>

#include "rescuemap/core/rotation.hpp"

namespace rescuemap::frame3dtk {

const Eigen::Matrix3d& S() {
  // Rows: x = z3, y = -x3, z = y3.
  static const Eigen::Matrix3d s = (Eigen::Matrix3d() << 0, 0, 1, -1, 0, 0, 0, 1, 0).finished();
  return s;
}

Eigen::Vector3d point_to_ours(const Eigen::Vector3d& p) { return S() * p * kMetresPerUnit; }
Eigen::Vector3d point_to_3dtk(const Eigen::Vector3d& p) { return S().transpose() * p / kMetresPerUnit; }

void points_to_ours(std::span<Point3f> points) {
  for (auto& p : points) p = point_to_ours(p.cast<double>()).cast<float>();
}
void points_to_3dtk(std::span<Point3f> points) {
  for (auto& p : points) p = point_to_3dtk(p.cast<double>()).cast<float>();
}

Transform pose_to_ours(const Eigen::Matrix4d& T3) {
  const Eigen::Matrix3d R = S() * T3.topLeftCorner<3, 3>() * S().transpose();
  return make_transform(R, S() * T3.topRightCorner<3, 1>() * kMetresPerUnit);
}

Eigen::Matrix4d pose_to_3dtk(const Transform& T) {
  Eigen::Matrix4d M = Eigen::Matrix4d::Identity();
  M.topLeftCorner<3, 3>() = S().transpose() * T.linear() * S();
  M.topRightCorner<3, 1>() = S().transpose() * T.translation() / kMetresPerUnit;
  return M;
}

Transform pose_from_euler_deg(const Eigen::Vector3d& t_cm, const Eigen::Vector3d& euler_deg) {
  Eigen::Matrix4d M = Eigen::Matrix4d::Identity();
  M.topLeftCorner<3, 3>() = rotation_from_euler_xyz(euler_deg * (std::numbers::pi / 180.0));
  M.topRightCorner<3, 1>() = t_cm;
  return pose_to_ours(M);
}

void pose_to_euler_deg(const Transform& T, Eigen::Vector3d& t_cm, Eigen::Vector3d& euler_deg) {
  const Eigen::Matrix4d M = pose_to_3dtk(T);
  t_cm = M.topRightCorner<3, 1>();
  euler_deg = euler_xyz_from_rotation(M.topLeftCorner<3, 3>()) * (180.0 / std::numbers::pi);
}

}  // namespace rescuemap::frame3dtk
