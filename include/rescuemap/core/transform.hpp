#pragma once
// Rigid transforms in double precision, named by frame: T_a_b maps points given
// in frame b into frame a (p_a = T_a_b * p_b), so T_a_c = T_a_b * T_b_c.

#include <span>
#include <vector>

#include <Eigen/Geometry>

#include "rescuemap/core/point_cloud.hpp"

namespace rescuemap {

using Transform = Eigen::Isometry3d;

Transform make_transform(const Eigen::Matrix3d& R, const Eigen::Vector3d& t);

// Rigid-body check: R orthonormal within tol, det(R) = +1, last row (0 0 0 1).
bool is_rigid(const Eigen::Matrix4d& M, double tol = 1e-6);

// Projects a nearly rigid 4x4 matrix (e.g. read from text with 6 decimals) to the
// nearest rigid transform (SVD polar decomposition). Throws InvalidArgument if
// the matrix is far from rigid (a reflection, a scale, a non-affine last row).
Transform rigid_from_matrix(const Eigen::Matrix4d& M, double tol = 1e-3);

// Rotation angle of T in radians (0..pi) and translation norm: the usual pose
// error measures.
double rotation_angle(const Transform& T);
double translation_norm(const Transform& T);

// Applies T to every point (computed in double, stored in float).
void transform_in_place(const Transform& T, std::span<Point3f> points);
PointCloud transformed(const PointCloud& cloud, const Transform& T);

}  // namespace rescuemap
