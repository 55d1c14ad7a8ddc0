#include "rescuemap/icp/minimizers/svd.hpp"

#include <Eigen/SVD>

namespace rescuemap {

// Arun, Huang & Blostein, "Least-squares fitting of two 3-D point sets", PAMI 1987:
// H = Σ q_i q_i'ᵀ (q = centred data d, q' = centred model m), H = U Λ Vᵀ, X = V Uᵀ.
// When det X = −1 (noisy or planar data), X is a reflection; the best proper
// rotation flips the singular vector of the smallest singular value (Umeyama
// 1991): R = V diag(1, 1, det(V Uᵀ)) Uᵀ.
MinimizerResult minimize_svd(const PairStatistics& s) {
  MinimizerResult r = check_pair_statistics(s);
  if (!r.ok()) return r;
  const Eigen::JacobiSVD<Eigen::Matrix3d> svd(s.cross_covariance(), Eigen::ComputeFullU | Eigen::ComputeFullV);
  const Eigen::Matrix3d& U = svd.matrixU();
  const Eigen::Matrix3d& V = svd.matrixV();
  Eigen::Vector3d diag(1.0, 1.0, (V * U.transpose()).determinant() < 0.0 ? -1.0 : 1.0);
  const Eigen::Matrix3d R = V * diag.asDiagonal() * U.transpose();
  r.T = compose_from_rotation(s, R);
  return r;
}

}  // namespace rescuemap
