#pragma once
// How uncertain is a scan's pose after a chain of registrations? The loop
// search radius grows with it (loop_closure.hpp), so candidates survive drift.
//
// Covariances are 6x6 over the perturbation the pose graph uses (pose_graph.hpp):
// T ← (R·Exp(ω), t + R·v), ordered (ω, v), in the scan's own frame. Compounding
// T_map_j = T_map_i · Z with Z = (R_z, t_z) (Smith & Cheeseman 1986, first order):
//
//   Σ_j = J Σ_i Jᵀ + Σ_Z,   J = [[R_zᵀ, 0], [−R_zᵀ[t_z]×, R_zᵀ]].
//
// An edge's own covariance Σ_Z comes from a drift model, not from the point pairs:
// the LUM-style point-pair information (icp_information) treats every pair as an
// independent measurement and is overconfident by orders of magnitude on real
// scans (neighbouring pairs share the same surface errors), which would shrink the
// search radius to nothing. The model: standard deviations per axis of
//   translation  drift_translation · ‖t_z‖ + floor_translation   (m)
//   rotation     drift_rotation · ‖t_z‖ + floor_rotation          (rad)
// i.e. a fraction of the step (odometry-style error growth, Thrun et al.,
// Probabilistic Robotics, §5.4) plus a floor for turns on the spot.

#include <Eigen/Core>

#include "rescuemap/core/transform.hpp"

namespace rescuemap {

using Matrix6d = Eigen::Matrix<double, 6, 6>;

struct DriftModel {
  double drift_translation = 0.02;     // σ per metre travelled, per axis [0, 1]
  double floor_translation = 0.02;     // m per step [0, 10]
  double drift_rotation_deg = 0.5;     // deg of σ per metre travelled [0, 90]
  double floor_rotation_deg = 0.3;     // deg per step [0, 90]
  void validate() const;
};

// Σ_Z of one step Z (the model above).
Matrix6d step_covariance(const Transform& Z, const DriftModel& model);

// Σ_j from Σ_i and the step Z = T_i_j with covariance sigma_z.
Matrix6d compound_covariance(const Matrix6d& sigma_i, const Transform& Z, const Matrix6d& sigma_z);

// The position's covariance in the map frame (3x3) of a pose with covariance sigma.
Eigen::Matrix3d position_covariance_in_map(const Transform& T_map_scan, const Matrix6d& sigma);

}  // namespace rescuemap
