#include "rescuemap/icp/minimizers/symmetric_eigen4.hpp"

#include <Eigen/Eigenvalues>

namespace rescuemap {

SymmetricEigen4 symmetric_eigen4(const Eigen::Matrix4d& A) {
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix4d> eig(A);
  return {eig.eigenvalues(), eig.eigenvectors()};
}

}  // namespace rescuemap
