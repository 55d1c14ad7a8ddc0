#pragma once
// 3DTK / uos frame conventions <-> ours.
//
// 3DTK: left-handed, x right, y up, z forward, centimetres. Ours: right-handed,
// x forward, y left, z up, metres. The map between them is the reflection
// S (det S = -1): x = z3/100, y = -x3/100, z = y3/100 (the inverse of 3DTK's
// Riegl importer, see ../shared/data/README.md). For poses R' = S·R·Sᵀ,
// t' = S·t/100: conjugating by S keeps det R' = +1, so a 3DTK pose becomes a
// proper rotation in our frame. Never simply relabel the axes.

#include <span>

#include <Eigen/Geometry>

#include "rescuemap/core/point_cloud.hpp"
#include "rescuemap/core/transform.hpp"

namespace rescuemap::frame3dtk {

// The axis permutation with sign, without the unit change.
const Eigen::Matrix3d& S();

inline constexpr double kMetresPerUnit = 0.01;  // 3DTK centimetres

Eigen::Vector3d point_to_ours(const Eigen::Vector3d& p_3dtk);
Eigen::Vector3d point_to_3dtk(const Eigen::Vector3d& p_ours);
void points_to_ours(std::span<Point3f> points);  // in place
void points_to_3dtk(std::span<Point3f> points);  // in place

// A 3DTK pose (R, t in cm, p_world = R·p + t, both in 3DTK frames) as our T.
Transform pose_to_ours(const Eigen::Matrix4d& T_3dtk);
Eigen::Matrix4d pose_to_3dtk(const Transform& T_ours);

// A `.pose` file's six numbers: translation in cm, Euler angles in degrees
// (R = Rx·Ry·Rz), in the 3DTK frame. Returns the pose in our frame.
Transform pose_from_euler_deg(const Eigen::Vector3d& t_cm, const Eigen::Vector3d& euler_deg);
// Inverse: our pose back to 3DTK's (t_cm, euler_deg).
void pose_to_euler_deg(const Transform& T_ours, Eigen::Vector3d& t_cm, Eigen::Vector3d& euler_deg);

}  // namespace rescuemap::frame3dtk
