#include "rescuemap/sensor/pose6.hpp"

#include "rescuemap/core/rotation.hpp"

namespace rescuemap {

Transform to_transform(const Pose6& p) {
  return make_transform(rotation_from_rpy(p.roll, p.pitch, p.yaw), Eigen::Vector3d(p.x, p.y, p.z));
}

Pose6 pose6_from_transform(const Transform& T) {
  const Eigen::Vector3d rpy = rpy_from_rotation(T.linear());
  const Eigen::Vector3d t = T.translation();
  return Pose6{t.x(), t.y(), t.z(), rpy.x(), rpy.y(), rpy.z()};
}

}  // namespace rescuemap
