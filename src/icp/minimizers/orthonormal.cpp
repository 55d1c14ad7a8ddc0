#include "rescuemap/icp/minimizers/orthonormal.hpp"

#include <cmath>

#include <Eigen/Eigenvalues>

namespace rescuemap {

// Horn, Hilden & Negahdaripour, "Closed-form solution of absolute orientation
// using orthonormal matrices", JOSA A 1988: M = Σ m'_i d'_iᵀ (Horn's
// Σ r'_r r'_lᵀ), R = M (MᵀM)^-1/2 with (MᵀM)^-1/2 = Σ u_i u_iᵀ / √λ_i from the
// eigen-decomposition of MᵀM (λ1 >= λ2 >= λ3).
//
// The paper's §5 covers rank(M) = 2 (coplanar points, λ3 = 0): the third term
// is replaced by ±(M u1/√λ1 × M u2/√λ2) u3ᵀ, sign chosen for det R = +1. We use
// that form in every case: with û_i = M u_i/√λ_i,
//   R = û1 u1ᵀ + û2 u2ᵀ + (û1 × û2)(u1 × u2)ᵀ,
// which equals M (MᵀM)^-1/2 whenever det M > 0, gives the best proper rotation
// when det M < 0 (where M (MᵀM)^-1/2 would be a reflection), and never divides
// by the smallest (possibly zero or noise-dominated) eigenvalue.
MinimizerResult minimize_orthonormal(const PairStatistics& s) {
  MinimizerResult r = check_pair_statistics(s);
  if (!r.ok()) return r;
  const Eigen::Matrix3d M = s.cross_covariance().transpose();
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(M.transpose() * M);  // ascending eigenvalues
  const Eigen::Vector3d u1 = eig.eigenvectors().col(2);
  const Eigen::Vector3d u2 = eig.eigenvectors().col(1);
  const double l1 = eig.eigenvalues()(2), l2 = eig.eigenvalues()(1);
  if (!(l2 > 1e-24 * l1)) {
    r.status = MinimizerStatus::kDegenerate;
    r.failure = "orthonormal: MᵀM has rank < 2 (collinear points)";
    return r;
  }
  const Eigen::Vector3d h1 = M * u1 / std::sqrt(l1);
  Eigen::Vector3d h2 = M * u2 / std::sqrt(l2);
  // Re-orthogonalise h2 against h1 (exact in exact arithmetic; removes rounding).
  const Eigen::Vector3d h1n = h1.normalized();
  h2 = (h2 - h2.dot(h1n) * h1n).normalized();
  const Eigen::Matrix3d R = h1n * u1.transpose() + h2 * u2.transpose() + h1n.cross(h2) * u1.cross(u2).transpose();
  r.T = compose_from_rotation(s, R);
  return r;
}

}  // namespace rescuemap
