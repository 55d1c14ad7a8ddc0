#pragma once
// Rotation parametrisations and conversions between them. Angles in radians
// inside the library; degrees appear only in files, at the I/O edge.

#include <Eigen/Geometry>

namespace rescuemap {

// 3DTK's Euler convention (globals.icc EulerToMatrix4): R = Rx(a)·Ry(b)·Rz(c).
Eigen::Matrix3d rotation_from_euler_xyz(const Eigen::Vector3d& angles_rad);
// Inverse of rotation_from_euler_xyz; b in [-pi/2, pi/2]. At gimbal lock
// (|b| = pi/2) c is set to 0 and a carries the whole remaining rotation.
Eigen::Vector3d euler_xyz_from_rotation(const Eigen::Matrix3d& R);

// Roll-pitch-yaw as robots report them (REP 103): R = Rz(yaw)·Ry(pitch)·Rx(roll).
Eigen::Matrix3d rotation_from_rpy(double roll, double pitch, double yaw);
Eigen::Vector3d rpy_from_rotation(const Eigen::Matrix3d& R);  // (roll, pitch, yaw)

// Unit quaternion (Hamilton, w >= 0 after normalisation) <-> matrix.
Eigen::Quaterniond quaternion_from_rotation(const Eigen::Matrix3d& R);
Eigen::Matrix3d rotation_from_quaternion(const Eigen::Quaterniond& q);

// Axis-angle as a rotation vector (axis * angle, angle in [0, pi]).
Eigen::Vector3d rotation_vector_from_rotation(const Eigen::Matrix3d& R);
Eigen::Matrix3d rotation_from_rotation_vector(const Eigen::Vector3d& v);

// The cross-product matrix [v]×, so that [v]× w = v × w.
Eigen::Matrix3d skew(const Eigen::Vector3d& v);

}  // namespace rescuemap
