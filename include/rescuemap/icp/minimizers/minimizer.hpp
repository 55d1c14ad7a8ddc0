#pragma once
// The one signature every closed-form point-to-point minimiser shares:
//   MinimizerResult minimize_<name>(const PairStatistics&)
// returns the rigid (R, t) minimising Σ w_i ‖m_i − (R·d_i + t)‖², i.e.
// T_m_d with m ≈ T·d. Degenerate input is reported in `status`, never as NaN.

#include <span>
#include <string>

#include <Eigen/Core>

#include "rescuemap/core/transform.hpp"
#include "rescuemap/icp/icp_params.hpp"
#include "rescuemap/icp/minimizers/pair_statistics.hpp"

namespace rescuemap {

enum class MinimizerStatus {
  kOk,
  kTooFewPairs,  // fewer than 3 pairs
  kZeroWeight,   // total weight <= 0 or not finite
  kDegenerate,   // the rotation is not determined (all points collinear or coincident, singular system)
};

struct MinimizerResult {
  Transform T = Transform::Identity();  // T_m_d; identity unless status == kOk
  MinimizerStatus status = MinimizerStatus::kOk;
  std::string failure;                  // human-readable reason when status != kOk
  bool ok() const { return status == MinimizerStatus::kOk; }
};

using PointMinimizer = MinimizerResult (*)(const PairStatistics&);

// The closed-form point-to-point minimiser for `kind`; throws InvalidArgument for kPointToPlane
// (which needs normals: see point_to_plane.hpp).
PointMinimizer point_minimizer(MinimizerKind kind);

// Shared degeneracy test: count < 3, zero weight, or rank(cross_covariance) < 2
// (singular values σ2 <= 1e-12·σ1: collinear or coincident points). Returns a
// result with status != kOk for degenerate input, kOk otherwise.
MinimizerResult check_pair_statistics(const PairStatistics& s);

// Translation once the rotation is known: t = m̄ − R·d̄ in absolute coordinates
// (the references added back).
Transform compose_from_rotation(const PairStatistics& s, const Eigen::Matrix3d& R);

// Direct entry point from explicit pairs (tests, tools): accumulates the
// statistics relative to the weighted centroids (two passes) and calls the
// minimiser for `kind` (point-to-point kinds only). weights empty = all 1.
MinimizerResult minimize_pairs(MinimizerKind kind, std::span<const Eigen::Vector3d> m,
                               std::span<const Eigen::Vector3d> d, std::span<const double> weights = {});

}  // namespace rescuemap
