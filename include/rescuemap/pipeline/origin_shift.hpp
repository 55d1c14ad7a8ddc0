#pragma once
// The run origin of georeferenced input (pipeline/scan_source.hpp, origin()).
// Points are loaded as p' = p - o (o in double, whole metres), so that a pose in
// the file's frame, T (p_world = T p_scan), becomes the conjugate
// T' = Tr(-o) T Tr(o) acting on shifted points in both frames, and back:
// T = Tr(o) T' Tr(-o). Both are exact rigid-motion identities; only the float
// storage of the points is relieved of the large offset.

#include <Eigen/Core>

#include "rescuemap/core/transform.hpp"

namespace rescuemap::pipeline {

inline Transform shift_pose_into_origin(const Transform& T, const Eigen::Vector3d& origin) {
  Transform out = T;
  // Tr(-o) T Tr(o): rotation unchanged, translation R o + t - o.
  out.translation() = T.linear() * origin + T.translation() - origin;
  return out;
}

inline Transform shift_pose_out_of_origin(const Transform& T_shifted, const Eigen::Vector3d& origin) {
  Transform out = T_shifted;
  // Tr(o) T' Tr(-o): translation t' - R o + o.
  out.translation() = T_shifted.translation() - T_shifted.linear() * origin + origin;
  return out;
}

}  // namespace rescuemap::pipeline
