#pragma once
// Trajectory errors against a reference: absolute trajectory error (ATE) and
// relative pose error (RPE), as defined for the TUM RGB-D benchmark
// (Sturm, Engelhard, Endres, Burgard, Cremers, "A Benchmark for the Evaluation
// of RGB-D SLAM Systems", IROS 2012, eq. 1-8).
//
// Both trajectories are sequences of T_world_body poses (metres, right-handed).
// Pipeline: associate estimate and reference poses (by index or by timestamp),
// optionally align the estimate onto the reference (SE(3), closed form on the
// positions), then
//   ATE_i = Q_i^-1 · S · P_i          (Q reference, P estimate, S alignment)
//   RPE_i = (Q_i^-1 Q_{i+Δ})^-1 · (P_i^-1 P_{i+Δ})
// and report statistics of their translation norms and rotation angles.
// RPE does not depend on the alignment (S cancels).

#include <cstddef>
#include <span>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "rescuemap/core/transform.hpp"

namespace rescuemap {

enum class Association {
  kIndex,      // pose i of the estimate with pose i of the reference
  kTimestamp,  // each estimate pose with the reference pose closest in time (one-to-one)
};
enum class Alignment {
  kNone,  // compare in the frames as given
  kSe3,   // rigid alignment of the estimate's positions onto the reference's (Umeyama 1991 / Horn 1987)
};

// "index" / "timestamp", "none" / "se3" <-> enums; throws InvalidArgument naming the allowed values.
Association association_from_name(const std::string& name);
std::string association_name(Association a);
Alignment alignment_from_name(const std::string& name);
std::string alignment_name(Alignment a);

struct TrajectoryErrorParams {
  Association association = Association::kIndex;
  double max_time_diff = 0.02;  // s, kTimestamp: largest |t_est - t_ref| accepted, [0, 1e6]
  Alignment alignment = Alignment::kNone;
  int rpe_delta = 1;            // RPE over associated pairs (i, i + delta), [1, 1e6]

  // Throws InvalidArgument naming the field and its allowed range.
  void validate() const;
};

// One associated pair: estimate[estimate_index] <-> reference[reference_index].
struct PosePair {
  std::size_t estimate_index = 0;
  std::size_t reference_index = 0;
};

// Pairs (i, i) for i < min(n_estimate, n_reference).
std::vector<PosePair> associate_by_index(std::size_t n_estimate, std::size_t n_reference);

// For every estimate stamp the closest reference stamp within max_time_diff;
// each reference pose is used at most once (closest pairs win, as TUM's
// associate.py does). Stamps need not be sorted. Result sorted by estimate index.
// Throws InvalidArgument for a non-finite stamp.
std::vector<PosePair> associate_by_timestamp(std::span<const double> estimate_stamps,
                                             std::span<const double> reference_stamps, double max_time_diff);

// Least-squares rigid transform T (R, t) minimising Σ ‖dst_i − (R·src_i + t)‖²
// over corresponding columns, in closed form: Umeyama, "Least-squares estimation
// of transformation parameters between two point patterns", IEEE PAMI 13(4) 1991,
// eq. 34-42 (the SVD form of Horn's 1987 absolute orientation), with the
// reflection correction of eq. 43. Needs >= 3 points, not all collinear for a
// unique answer (collinear sets still give a minimiser). Throws InvalidArgument
// for fewer than 3 points or mismatched sizes.
Transform align_umeyama(const Eigen::Matrix3Xd& src, const Eigen::Matrix3Xd& dst);

struct ErrorStats {
  double rmse = 0.0;
  double mean = 0.0;
  double median = 0.0;
  double max = 0.0;
};
// Statistics of a set of non-negative errors (all zero for an empty set).
ErrorStats error_stats(std::vector<double> values);

struct TrajectoryErrorResult {
  std::size_t estimate_poses = 0;
  std::size_t reference_poses = 0;
  std::vector<PosePair> pairs;                          // the association used
  Transform T_reference_estimate = Transform::Identity();  // the alignment S (identity for kNone)

  ErrorStats ate_trans;                 // m, translation part of ATE_i over all pairs
  ErrorStats ate_rot;                   // deg, rotation angle of ATE_i
  std::vector<double> ate_trans_per_pair;  // m, one per pair (same order as pairs)

  std::size_t rpe_pairs = 0;            // number of (i, i + delta) pairs
  ErrorStats rpe_trans;                 // m
  ErrorStats rpe_rot;                   // deg
};

// Evaluates `estimate` against `reference` after associating them with the given
// pairs. Throws InvalidArgument when pairs is empty, an index is out of range,
// or SE(3) alignment is asked for with fewer than 3 pairs.
TrajectoryErrorResult trajectory_error(std::span<const Transform> estimate, std::span<const Transform> reference,
                                       std::vector<PosePair> pairs, const TrajectoryErrorParams& params);

// Association from params (stamps are needed for kTimestamp and must match the
// pose counts), then trajectory_error().
TrajectoryErrorResult trajectory_error(std::span<const Transform> estimate, std::span<const double> estimate_stamps,
                                       std::span<const Transform> reference, std::span<const double> reference_stamps,
                                       const TrajectoryErrorParams& params);

}  // namespace rescuemap
