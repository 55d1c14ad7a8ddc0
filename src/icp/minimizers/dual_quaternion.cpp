#include "rescuemap/icp/minimizers/dual_quaternion.hpp"

#include <Eigen/Geometry>

#include "rescuemap/icp/minimizers/symmetric_eigen4.hpp"

namespace rescuemap {

namespace {
// 4x4 matrices of quaternion products with a pure quaternion a = (0, a), in
// (w, x, y, z) order: Q(a)·r = a ⊗ r and W(a)·r = r ⊗ a (Walker et al. eq. 8).
Eigen::Matrix4d Q(const Eigen::Vector3d& a) {
  Eigen::Matrix4d M;
  M << 0, -a.x(), -a.y(), -a.z(),  //
      a.x(), 0, -a.z(), a.y(),     //
      a.y(), a.z(), 0, -a.x(),     //
      a.z(), -a.y(), a.x(), 0;
  return M;
}
Eigen::Matrix4d W(const Eigen::Vector3d& a) {
  Eigen::Matrix4d M;
  M << 0, -a.x(), -a.y(), -a.z(),  //
      a.x(), 0, a.z(), -a.y(),     //
      a.y(), -a.z(), 0, a.x(),     //
      a.z(), a.y(), -a.x(), 0;
  return M;
}
}  // namespace

// Walker, Shao & Volz, "Estimating 3-D location parameters using dual number
// quaternions", CVGIP: Image Understanding 1991, §3 (points only, no normals).
// The pose is the dual quaternion r + εs with R·x = r ⊗ x ⊗ r* and
// t = 2 s ⊗ r*. Multiplying the residual m − R d − t on the right by r (norm
// preserving) gives (Q(m) − W(d))·r − 2s, so the cost is quadratic in (r, s):
//   E = const − rᵀ(C1 + C1ᵀ)r − 4 sᵀ C r + 4 Σw sᵀs,
//   C1 = Σ w Q(m)ᵀ W(d),  C = Σ w (Q(m) − W(d)) = Q(Σ w m) − W(Σ w d)
// (the paper's C1, C2, C3 up to their constant factors). Minimising over s
// gives s = C r / (2 Σw); substituting back, r maximises rᵀ A r with
//   A = C1 + C1ᵀ + Cᵀ C / Σw,
// i.e. r is the eigenvector of A's largest eigenvalue (the paper's eq. 41-43).
// Unlike the other three minimisers it does not centre the points first: it
// works on the pairs relative to the (arbitrary) reference points, and the
// translation comes out of the same quadratic form. C1 is bilinear in (m, d),
// so it follows from Σ w d mᵀ; C is linear, so it follows from Σ w d, Σ w m.
MinimizerResult minimize_dual_quaternion(const PairStatistics& s) {
  MinimizerResult r = check_pair_statistics(s);
  if (!r.ok()) return r;
  Eigen::Matrix4d C1 = Eigen::Matrix4d::Zero();
  for (int a = 0; a < 3; ++a)
    for (int b = 0; b < 3; ++b)
      C1 += s.sum_wdm(b, a) * Q(Eigen::Vector3d::Unit(a)).transpose() * W(Eigen::Vector3d::Unit(b));
  const Eigen::Matrix4d C = Q(s.sum_wm) - W(s.sum_wd);
  const Eigen::Matrix4d A = C1 + C1.transpose() + C.transpose() * C / s.sum_w;
  const SymmetricEigen4 eig = symmetric_eigen4(A);  // ascending
  const double spread = eig.values(3) - eig.values(0);
  if (!(eig.values(3) - eig.values(2) > 1e-12 * spread)) {
    r.status = MinimizerStatus::kDegenerate;
    r.failure = "dual quaternion: largest eigenvalue of A is not simple (collinear points)";
    return r;
  }
  const Eigen::Vector4d rv = eig.vectors.col(3).normalized();
  const Eigen::Vector4d sv = C * rv / (2.0 * s.sum_w);
  const Eigen::Quaterniond rq(rv(0), rv(1), rv(2), rv(3));
  const Eigen::Quaterniond sq(sv(0), sv(1), sv(2), sv(3));
  const Eigen::Matrix3d R = rq.toRotationMatrix();
  const Eigen::Vector3d t_local = 2.0 * (sq * rq.conjugate()).vec();
  // Back from the reference-relative frame: m = R d + ref_m + t' − R ref_d.
  r.T = make_transform(R, s.ref_m + t_local - R * s.ref_d);
  return r;
}

}  // namespace rescuemap
