#include "rescuemap/icp/minimizers/quaternion.hpp"

#include <Eigen/Geometry>

#include "rescuemap/icp/minimizers/symmetric_eigen4.hpp"

namespace rescuemap {

// Horn, "Closed-form solution of absolute orientation using unit quaternions",
// JOSA A 1987, §4: with S_ab = Σ w d'_a m'_b (d = "left", m = "right" set), the
// unit quaternion q = (w, x, y, z) maximising Σ w m'·(q d' q*) is the
// eigenvector of the largest eigenvalue of the symmetric 4x4 N below.
MinimizerResult minimize_quaternion(const PairStatistics& s) {
  MinimizerResult r = check_pair_statistics(s);
  if (!r.ok()) return r;
  const Eigen::Matrix3d S = s.cross_covariance();
  const double sxx = S(0, 0), sxy = S(0, 1), sxz = S(0, 2);
  const double syx = S(1, 0), syy = S(1, 1), syz = S(1, 2);
  const double szx = S(2, 0), szy = S(2, 1), szz = S(2, 2);
  Eigen::Matrix4d N;
  N << sxx + syy + szz, syz - szy, szx - sxz, sxy - syx,  //
      syz - szy, sxx - syy - szz, sxy + syx, szx + sxz,   //
      szx - sxz, sxy + syx, -sxx + syy - szz, syz + szy,  //
      sxy - syx, szx + sxz, syz + szy, -sxx - syy + szz;
  const SymmetricEigen4 eig = symmetric_eigen4(N);  // ascending
  const Eigen::Vector4d q = eig.vectors.col(3);
  // Equal largest eigenvalues: the rotation is not unique (Horn §4.D, collinear points).
  const double spread = eig.values(3) - eig.values(0);
  if (!(eig.values(3) - eig.values(2) > 1e-12 * spread)) {
    r.status = MinimizerStatus::kDegenerate;
    r.failure = "quaternion: largest eigenvalue of N is not simple (collinear points)";
    return r;
  }
  const Eigen::Quaterniond quat(q(0), q(1), q(2), q(3));
  r.T = compose_from_rotation(s, quat.normalized().toRotationMatrix());
  return r;
}

}  // namespace rescuemap
