#include "rescuemap/icp/minimizers/point_to_plane.hpp"

#include <cmath>
#include <string>

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>

#include "rescuemap/core/error.hpp"
#include "rescuemap/core/rotation.hpp"

namespace rescuemap {

void PlaneStatistics::merge(const PlaneStatistics& o) {
  if (o.ref != ref) throw InvalidArgument("PlaneStatistics::merge: blocks have different reference points");
  count += o.count;
  sum_w += o.sum_w;
  JtJ += o.JtJ;
  Jtr += o.Jtr;
}

MinimizerResult minimize_point_to_plane(const PlaneStatistics& s) {
  MinimizerResult r;
  if (s.count < 6) {
    // Six unknowns: fewer than six pairs can never determine them.
    r.status = MinimizerStatus::kTooFewPairs;
    r.failure = "point-to-plane needs at least 6 point pairs (" + std::to_string(s.count) + ")";
    return r;
  }
  if (!std::isfinite(s.sum_w) || !(s.sum_w > 0.0)) {
    r.status = MinimizerStatus::kZeroWeight;
    r.failure = "total pair weight is zero or not finite";
    return r;
  }
  if (!s.JtJ.allFinite() || !s.Jtr.allFinite()) {
    r.status = MinimizerStatus::kDegenerate;
    r.failure = "point-to-plane normal equations are not finite";
    return r;
  }
  // Scale the rotation unknowns by the pairs' RMS lever arm L so both blocks
  // are in metres: x' = (L ω, t), JᵀJ' = D JᵀJ D with D = diag(1/L, 1/L, 1/L, 1, 1, 1).
  const double lever2 = s.JtJ.topLeftCorner<3, 3>().trace() / s.sum_w;  // ≈ mean |d − c|² (for unit n: Σ|d×n|²)
  const double L = lever2 > 0.0 ? std::sqrt(lever2) : 1.0;
  Vector6d dscale;
  dscale << 1.0 / L, 1.0 / L, 1.0 / L, 1.0, 1.0, 1.0;
  const Matrix6d A = dscale.asDiagonal() * s.JtJ * dscale.asDiagonal();
  const Vector6d b = dscale.asDiagonal() * s.Jtr;
  const Eigen::SelfAdjointEigenSolver<Matrix6d> eig(A, Eigen::EigenvaluesOnly);
  if (!(eig.eigenvalues()(0) > 1e-10 * eig.eigenvalues()(5))) {
    r.status = MinimizerStatus::kDegenerate;
    r.failure = "point-to-plane normal equations are singular (normals do not constrain all six degrees of freedom)";
    return r;
  }
  const Vector6d xs = A.ldlt().solve(-b);
  const Vector6d x = dscale.asDiagonal() * xs;
  const Eigen::Matrix3d R = rotation_from_rotation_vector(x.head<3>());
  // d' = R (d − c) + c + t  =>  T = [R | c + t − R c].
  r.T = make_transform(R, s.ref + x.tail<3>() - R * s.ref);
  return r;
}

MinimizerResult minimize_point_to_plane_pairs(std::span<const Eigen::Vector3d> m, std::span<const Eigen::Vector3d> d,
                                              std::span<const Eigen::Vector3d> normals,
                                              std::span<const double> weights) {
  if (m.size() != d.size() || normals.size() != m.size())
    throw InvalidArgument("minimize_point_to_plane_pairs: sizes differ (" + std::to_string(m.size()) + " model, " +
                          std::to_string(d.size()) + " data, " + std::to_string(normals.size()) + " normals)");
  if (!weights.empty() && weights.size() != m.size())
    throw InvalidArgument("minimize_point_to_plane_pairs: " + std::to_string(weights.size()) + " weights for " +
                          std::to_string(m.size()) + " pairs");
  Eigen::Vector3d c = Eigen::Vector3d::Zero();
  for (const auto& p : d) c += p;
  if (!d.empty()) c /= static_cast<double>(d.size());
  PlaneStatistics s(c);
  for (std::size_t i = 0; i < m.size(); ++i) s.add(m[i], d[i], normals[i], weights.empty() ? 1.0 : weights[i]);
  return minimize_point_to_plane(s);
}

}  // namespace rescuemap
