#include "rescuemap/icp/minimizers/symmetric_eigen4.hpp"

#include <Eigen/Eigenvalues>

namespace rescuemap {

// GCC 12 at -O3 -march=native (AVX-512) reports `__Y` used uninitialised inside its
// own avx512fintrin.h when Eigen's 4x4 solver is inlined here: the same false
// positive that cmake/RescuemapTargets.cmake silences as -Wmaybe-uninitialized, in
// its definite form. Only this function is exempted.
#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wuninitialized"
#endif
SymmetricEigen4 symmetric_eigen4(const Eigen::Matrix4d& A) {
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix4d> eig(A);
  return {eig.eigenvalues(), eig.eigenvectors()};
}
#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic pop
#endif

}  // namespace rescuemap
