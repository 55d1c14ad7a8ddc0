#include "rescuemap/icp/minimizers/minimizer.hpp"

#include <cmath>
#include <string>

#include <Eigen/SVD>

#include "rescuemap/core/error.hpp"
#include "rescuemap/icp/minimizers/dual_quaternion.hpp"
#include "rescuemap/icp/minimizers/orthonormal.hpp"
#include "rescuemap/icp/minimizers/quaternion.hpp"
#include "rescuemap/icp/minimizers/svd.hpp"

namespace rescuemap {

void PairStatistics::merge(const PairStatistics& o) {
  if (o.ref_m != ref_m || o.ref_d != ref_d)
    throw InvalidArgument("PairStatistics::merge: blocks have different reference points");
  count += o.count;
  sum_w += o.sum_w;
  sum_wm += o.sum_wm;
  sum_wd += o.sum_wd;
  sum_wdm += o.sum_wdm;
}

PointMinimizer point_minimizer(MinimizerKind kind) {
  switch (kind) {
    case MinimizerKind::kSvd: return &minimize_svd;
    case MinimizerKind::kHornOrthonormal: return &minimize_orthonormal;
    case MinimizerKind::kHornQuaternion: return &minimize_quaternion;
    case MinimizerKind::kDualQuaternion: return &minimize_dual_quaternion;
    case MinimizerKind::kPointToPlane:
    case MinimizerKind::kGicp:
    case MinimizerKind::kVgicp: break;
  }
  throw InvalidArgument("point_minimizer: '" + minimizer_name(kind) +
                        "' is not a point-to-point minimiser (allowed: svd, ortho, quat, dualquat)");
}

MinimizerResult check_pair_statistics(const PairStatistics& s) {
  MinimizerResult r;
  if (s.count < 3) {
    r.status = MinimizerStatus::kTooFewPairs;
    r.failure = "fewer than 3 point pairs (" + std::to_string(s.count) + ")";
    return r;
  }
  if (!std::isfinite(s.sum_w) || !(s.sum_w > 0.0)) {
    r.status = MinimizerStatus::kZeroWeight;
    r.failure = "total pair weight is zero or not finite";
    return r;
  }
  if (!s.sum_wdm.allFinite() || !s.sum_wm.allFinite() || !s.sum_wd.allFinite()) {
    r.status = MinimizerStatus::kDegenerate;
    r.failure = "pair statistics are not finite";
    return r;
  }
  // Rank of H = Σ w (d − d̄)(m − m̄)ᵀ: rank <= 1 means every pair lies on one line
  // (or one point) in d or in m, and the rotation about that line is free.
  const Eigen::Vector3d sv = Eigen::JacobiSVD<Eigen::Matrix3d>(s.cross_covariance()).singularValues();
  if (!(sv(0) > 0.0) || sv(1) <= 1e-12 * sv(0)) {
    r.status = MinimizerStatus::kDegenerate;
    r.failure = "point pairs are collinear or coincident: the rotation is not determined";
  }
  return r;
}

Transform compose_from_rotation(const PairStatistics& s, const Eigen::Matrix3d& R) {
  // m − ref_m ≈ R (d − ref_d) + t'  =>  m ≈ R d + (ref_m + t' − R ref_d), t' = m̄' − R d̄'.
  const Eigen::Vector3d t_local = s.centroid_m() - R * s.centroid_d();
  return make_transform(R, s.ref_m + t_local - R * s.ref_d);
}

MinimizerResult minimize_pairs(MinimizerKind kind, std::span<const Eigen::Vector3d> m,
                               std::span<const Eigen::Vector3d> d, std::span<const double> weights) {
  if (m.size() != d.size())
    throw InvalidArgument("minimize_pairs: " + std::to_string(m.size()) + " model points but " +
                          std::to_string(d.size()) + " data points");
  if (!weights.empty() && weights.size() != m.size())
    throw InvalidArgument("minimize_pairs: " + std::to_string(weights.size()) + " weights for " +
                          std::to_string(m.size()) + " pairs");
  const PointMinimizer solve = point_minimizer(kind);
  auto w = [&](std::size_t i) { return weights.empty() ? 1.0 : weights[i]; };
  // First pass: weighted centroids as reference points (keeps the second-pass sums small).
  Eigen::Vector3d cm = Eigen::Vector3d::Zero(), cd = Eigen::Vector3d::Zero();
  double sw = 0.0;
  for (std::size_t i = 0; i < m.size(); ++i) {
    cm += w(i) * m[i];
    cd += w(i) * d[i];
    sw += w(i);
  }
  if (sw > 0.0 && std::isfinite(sw)) {
    cm /= sw;
    cd /= sw;
  } else {
    cm.setZero();
    cd.setZero();
  }
  PairStatistics s(cm, cd);
  for (std::size_t i = 0; i < m.size(); ++i) s.add(m[i], d[i], w(i));
  return solve(s);
}

}  // namespace rescuemap
