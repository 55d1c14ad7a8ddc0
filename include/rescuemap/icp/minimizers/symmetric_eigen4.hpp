#pragma once
// Eigen-decomposition of a symmetric 4x4 matrix, shared by the two quaternion
// minimisers (Horn 1987 and Walker 1991 both take the eigenvector of the largest
// eigenvalue of a symmetric 4x4 matrix). One instantiation of Eigen's solver for the
// whole library: it is by far the most expensive template to compile.

#include <Eigen/Core>

namespace rescuemap {

struct SymmetricEigen4 {
  Eigen::Vector4d values;   // ascending
  Eigen::Matrix4d vectors;  // column i belongs to values(i)
};

SymmetricEigen4 symmetric_eigen4(const Eigen::Matrix4d& A);

}  // namespace rescuemap
