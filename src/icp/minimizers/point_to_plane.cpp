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

namespace detail {

MinimizerResult solve_linearised_step(std::size_t count, std::size_t min_count, double sum_w, const Matrix6d& JtJ,
                                      const Vector6d& Jtr, const Eigen::Vector3d& ref, const std::string& what) {
  MinimizerResult r;
  if (count < min_count) {
    // Six unknowns: too few pairs can never determine them.
    r.status = MinimizerStatus::kTooFewPairs;
    r.failure = what + " needs at least " + std::to_string(min_count) + " point pairs (" + std::to_string(count) + ")";
    return r;
  }
  if (!std::isfinite(sum_w) || !(sum_w > 0.0)) {
    r.status = MinimizerStatus::kZeroWeight;
    r.failure = "total pair weight is zero or not finite";
    return r;
  }
  if (!JtJ.allFinite() || !Jtr.allFinite()) {
    r.status = MinimizerStatus::kDegenerate;
    r.failure = what + " normal equations are not finite";
    return r;
  }
  // Scale the rotation unknowns by the pairs' RMS lever arm L so both blocks
  // are in metres: x' = (L ω, t), JᵀJ' = D JᵀJ D with D = diag(1/L, 1/L, 1/L, 1, 1, 1).
  // For point-to-plane (unit normals) tr(JᵀJ_tt) = Σw and L² ≈ mean |(d − c) × n|².
  const double tt = JtJ.bottomRightCorner<3, 3>().trace();
  const double lever2 = tt > 0.0 ? JtJ.topLeftCorner<3, 3>().trace() / tt : 0.0;
  const double L = lever2 > 0.0 ? std::sqrt(lever2) : 1.0;
  Vector6d dscale;
  dscale << 1.0 / L, 1.0 / L, 1.0 / L, 1.0, 1.0, 1.0;
  const Matrix6d A = dscale.asDiagonal() * JtJ * dscale.asDiagonal();
  const Vector6d b = dscale.asDiagonal() * Jtr;
  const Eigen::SelfAdjointEigenSolver<Matrix6d> eig(A, Eigen::EigenvaluesOnly);
  if (!(eig.eigenvalues()(0) > 1e-10 * eig.eigenvalues()(5))) {
    r.status = MinimizerStatus::kDegenerate;
    r.failure = what + " normal equations are singular (the pairs do not constrain all six degrees of freedom)";
    return r;
  }
  const Vector6d xs = A.ldlt().solve(-b);
  const Vector6d x = dscale.asDiagonal() * xs;
  const Eigen::Matrix3d R = rotation_from_rotation_vector(x.head<3>());
  // d' = R (d − c) + c + t  =>  T = [R | c + t − R c].
  r.T = make_transform(R, ref + x.tail<3>() - R * ref);
  return r;
}

}  // namespace detail

MinimizerResult minimize_point_to_plane(const PlaneStatistics& s) {
  return detail::solve_linearised_step(s.count, 6, s.sum_w, s.JtJ, s.Jtr, s.ref, "point-to-plane");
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
