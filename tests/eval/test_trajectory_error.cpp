#include <cmath>
#include <random>
#include <vector>

#include <Eigen/Geometry>
#include <gtest/gtest.h>

#include "rescuemap/core/error.hpp"
#include "rescuemap/core/rotation.hpp"
#include "rescuemap/eval/trajectory_error.hpp"
#include "rescuemap/core/units.hpp"

namespace rescuemap {
namespace {


Transform pose(double x, double y, double z, double yaw_rad) {
  return make_transform(rotation_from_rpy(0.0, 0.0, yaw_rad), {x, y, z});
}

// A wiggly 3D path with varying heading: not collinear, so SE(3) alignment is unique.
std::vector<Transform> random_trajectory(std::size_t n, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  std::vector<Transform> poses;
  Transform T = Transform::Identity();
  for (std::size_t i = 0; i < n; ++i) {
    poses.push_back(T);
    const Transform step = make_transform(rotation_from_rpy(0.05 * u(rng), 0.05 * u(rng), 0.4 * u(rng)),
                                          {1.0 + 0.3 * u(rng), 0.3 * u(rng), 0.1 * u(rng)});
    T = T * step;
  }
  return poses;
}

TrajectoryErrorParams params_with(Alignment a) {
  TrajectoryErrorParams p;
  p.alignment = a;
  return p;
}

TEST(TrajectoryError, IdenticalTrajectoriesGiveZero) {
  const auto traj = random_trajectory(20, 1);
  const auto r = trajectory_error(traj, {}, traj, {}, params_with(Alignment::kNone));
  EXPECT_EQ(r.pairs.size(), 20u);
  EXPECT_LT(r.ate_trans.max, 1e-12);
  EXPECT_LT(r.ate_rot.max, 1e-6);
  EXPECT_EQ(r.rpe_pairs, 19u);
  EXPECT_LT(r.rpe_trans.rmse, 1e-12);
}

TEST(TrajectoryError, ConstantOffsetGivesKnownAteAndZeroRpe) {
  // The estimate is the reference shifted by 0.3 m along world x: every ATE_i is 0.3 m,
  // consecutive relative motions are unchanged so RPE is 0.
  const auto ref = random_trajectory(15, 2);
  std::vector<Transform> est;
  const Transform shift = make_transform(Eigen::Matrix3d::Identity(), {0.3, 0.0, 0.0});
  for (const auto& T : ref) est.push_back(shift * T);
  const auto r = trajectory_error(est, {}, ref, {}, params_with(Alignment::kNone));
  EXPECT_NEAR(r.ate_trans.rmse, 0.3, 1e-12);
  EXPECT_NEAR(r.ate_trans.mean, 0.3, 1e-12);
  EXPECT_NEAR(r.ate_trans.median, 0.3, 1e-12);
  EXPECT_NEAR(r.ate_trans.max, 0.3, 1e-12);
  EXPECT_LT(r.ate_rot.rmse, 1e-6);
  EXPECT_LT(r.rpe_trans.rmse, 1e-12);
  EXPECT_LT(r.rpe_rot.rmse, 1e-6);
}

TEST(TrajectoryError, Se3AlignedCopyGivesZero) {
  const auto ref = random_trajectory(30, 3);
  const Transform S = make_transform(rotation_from_rpy(0.3, -0.2, 1.1), {5.0, -3.0, 2.0});
  std::vector<Transform> est;
  for (const auto& T : ref) est.push_back(S * T);
  const auto unaligned = trajectory_error(est, {}, ref, {}, params_with(Alignment::kNone));
  EXPECT_GT(unaligned.ate_trans.rmse, 1.0);
  const auto r = trajectory_error(est, {}, ref, {}, params_with(Alignment::kSe3));
  EXPECT_LT(r.ate_trans.max, 1e-9);
  EXPECT_LT(r.ate_rot.max, 1e-5);
  // The recovered alignment is S^-1.
  EXPECT_LT((r.T_reference_estimate.matrix() - S.inverse().matrix()).cwiseAbs().maxCoeff(), 1e-9);
  // RPE is alignment-invariant.
  EXPECT_NEAR(r.rpe_trans.rmse, unaligned.rpe_trans.rmse, 1e-9);
}

TEST(TrajectoryError, UmeyamaMatchesEigenOracle) {
  std::mt19937 rng(4);
  std::normal_distribution<double> n(0.0, 1.0);
  Eigen::Matrix3Xd src(3, 50), dst(3, 50);
  const Transform T = make_transform(rotation_from_rpy(0.7, 0.1, -2.0), {1.0, 2.0, 3.0});
  for (int i = 0; i < 50; ++i) {
    src.col(i) = Eigen::Vector3d(n(rng), n(rng), n(rng));
    dst.col(i) = T * Eigen::Vector3d(src.col(i)) + 0.05 * Eigen::Vector3d(n(rng), n(rng), n(rng));
  }
  const Transform ours = align_umeyama(src, dst);
  // Dynamic-size copies: the fixed-size instantiation trips a GCC 12 AVX-512 false positive.
  const Eigen::MatrixXd src_d = src, dst_d = dst;
  const Eigen::MatrixXd eigen = Eigen::umeyama(src_d, dst_d, false);
  EXPECT_LT((ours.matrix() - eigen).cwiseAbs().maxCoeff(), 1e-9);
}

TEST(TrajectoryError, UmeyamaNeverReturnsAReflection) {
  // Coplanar points mirrored through their plane: the best orthogonal map is a
  // reflection; the reflection correction must still return a proper rotation.
  Eigen::Matrix3Xd src(3, 4), dst(3, 4);
  src << 0, 1, 0, 1, 0, 0, 1, 1, 0, 0, 0, 0;
  dst = src;
  dst.row(0) *= -1.0;
  const Transform T = align_umeyama(src, dst);
  EXPECT_NEAR(T.linear().determinant(), 1.0, 1e-12);
}

TEST(TrajectoryError, HandComputedSmallCase) {
  // Reference: three poses on the x axis, 1 m apart, no rotation.
  // Estimate: second pose 0.1 m too far in y, third pose rotated by 10 deg about z.
  const std::vector<Transform> ref = {pose(0, 0, 0, 0), pose(1, 0, 0, 0), pose(2, 0, 0, 0)};
  const std::vector<Transform> est = {pose(0, 0, 0, 0), pose(1, 0.1, 0, 0), pose(2, 0, 0, 10 * kDeg)};
  const auto r = trajectory_error(est, {}, ref, {}, params_with(Alignment::kNone));
  // ATE translations: 0, 0.1, 0 -> rmse sqrt(0.01/3), mean 0.1/3, median 0, max 0.1.
  EXPECT_NEAR(r.ate_trans.rmse, std::sqrt(0.01 / 3.0), 1e-12);
  EXPECT_NEAR(r.ate_trans.mean, 0.1 / 3.0, 1e-12);
  EXPECT_NEAR(r.ate_trans.median, 0.0, 1e-12);
  EXPECT_NEAR(r.ate_trans.max, 0.1, 1e-12);
  // ATE rotations: 0, 0, 10 deg -> rmse 10/sqrt(3).
  EXPECT_NEAR(r.ate_rot.rmse, 10.0 / std::sqrt(3.0), 1e-9);
  // RPE: pair (0,1): est step (1, 0.1) vs ref (1, 0): error 0.1 m, 0 deg.
  //      pair (1,2): est step (1, -0.1) rotated 10 deg vs ref (1, 0): error sqrt(0.01) = 0.1 m, 10 deg.
  EXPECT_EQ(r.rpe_pairs, 2u);
  EXPECT_NEAR(r.rpe_trans.rmse, 0.1, 1e-12);
  EXPECT_NEAR(r.rpe_rot.rmse, std::sqrt(100.0 / 2.0), 1e-9);
  EXPECT_NEAR(r.rpe_rot.max, 10.0, 1e-9);
}

TEST(TrajectoryError, RpeDeltaSkipsPoses) {
  // A constant drift of 0.1 m per step along x: RPE over delta k is 0.1·k.
  std::vector<Transform> ref, est;
  for (int i = 0; i < 10; ++i) {
    ref.push_back(pose(i, 0, 0, 0));
    est.push_back(pose(1.1 * i, 0, 0, 0));
  }
  TrajectoryErrorParams p;
  p.rpe_delta = 3;
  const auto r = trajectory_error(est, {}, ref, {}, p);
  EXPECT_EQ(r.rpe_pairs, 7u);
  EXPECT_NEAR(r.rpe_trans.rmse, 0.3, 1e-12);
  EXPECT_NEAR(r.ate_trans.max, 0.9, 1e-12);
}

TEST(TrajectoryError, MedianOfEvenCountAveragesTheMiddle) {
  const ErrorStats s = error_stats({4.0, 1.0, 3.0, 2.0});
  EXPECT_DOUBLE_EQ(s.median, 2.5);
  EXPECT_DOUBLE_EQ(s.mean, 2.5);
  EXPECT_DOUBLE_EQ(s.max, 4.0);
  EXPECT_DOUBLE_EQ(s.rmse, std::sqrt(30.0 / 4.0));
}

TEST(TrajectoryError, TimestampAssociationIsOneToOneAndWithinTolerance) {
  const std::vector<double> est = {0.00, 0.10, 0.11, 0.30, 0.90};
  const std::vector<double> ref = {0.005, 0.105, 0.31, 0.50};
  const auto pairs = associate_by_timestamp(est, ref, 0.02);
  // 0.00-0.005, then 0.10 and 0.11 both want 0.105 (equal dt 0.005): the lower
  // estimate index wins; 0.30-0.31; 0.90 has no partner.
  ASSERT_EQ(pairs.size(), 3u);
  EXPECT_EQ(pairs[0].estimate_index, 0u);
  EXPECT_EQ(pairs[0].reference_index, 0u);
  EXPECT_EQ(pairs[1].estimate_index, 1u);
  EXPECT_EQ(pairs[1].reference_index, 1u);
  EXPECT_EQ(pairs[2].estimate_index, 3u);
  EXPECT_EQ(pairs[2].reference_index, 2u);
}

TEST(TrajectoryError, TimestampAssociationDropsUnmatchedPoses) {
  // The estimate has every second reference pose only (scan numbers as stamps).
  const auto ref = random_trajectory(10, 5);
  std::vector<Transform> est;
  std::vector<double> est_t, ref_t;
  for (std::size_t i = 0; i < ref.size(); ++i) ref_t.push_back(static_cast<double>(i));
  for (std::size_t i = 0; i < ref.size(); i += 2) {
    est.push_back(ref[i]);
    est_t.push_back(static_cast<double>(i));
  }
  TrajectoryErrorParams p;
  p.association = Association::kTimestamp;
  p.max_time_diff = 0.0;
  const auto r = trajectory_error(est, est_t, ref, ref_t, p);
  EXPECT_EQ(r.pairs.size(), 5u);
  EXPECT_LT(r.ate_trans.max, 1e-12);
  EXPECT_LT(r.rpe_trans.max, 1e-12);
  // By index the same data is badly off.
  const auto by_index = trajectory_error(est, est_t, ref, ref_t, TrajectoryErrorParams{});
  EXPECT_GT(by_index.ate_trans.max, 0.5);
}

TEST(TrajectoryError, RefusesBadInput) {
  const auto traj = random_trajectory(5, 6);
  TrajectoryErrorParams p;
  p.rpe_delta = 0;
  EXPECT_THROW(trajectory_error(traj, {}, traj, {}, p), InvalidArgument);
  p = {};
  p.max_time_diff = -1.0;
  EXPECT_THROW(p.validate(), InvalidArgument);
  EXPECT_THROW(trajectory_error(traj, traj, {}, TrajectoryErrorParams{}), InvalidArgument);  // no pairs
  const std::vector<Transform> two(traj.begin(), traj.begin() + 2);
  EXPECT_THROW(trajectory_error(two, {}, two, {}, params_with(Alignment::kSe3)), InvalidArgument);
  p = {};
  p.association = Association::kTimestamp;
  const std::vector<double> stamps = {0.0, 1.0};  // wrong count
  EXPECT_THROW(trajectory_error(traj, stamps, traj, stamps, p), InvalidArgument);
  const std::vector<double> nan_stamps = {0.0, std::nan("")};
  EXPECT_THROW(associate_by_timestamp(nan_stamps, stamps, 0.1), InvalidArgument);
  EXPECT_THROW(alignment_from_name("sim3"), InvalidArgument);
  EXPECT_THROW(association_from_name("nearest"), InvalidArgument);
  EXPECT_EQ(alignment_from_name("se3"), Alignment::kSe3);
  EXPECT_EQ(association_name(association_from_name("timestamp")), "timestamp");
}

TEST(TrajectoryError, Se3AlignmentWithTimestampsAndNoiseLeavesOnlyTheNoise) {
  // Estimate = S * reference + 1 cm isotropic position noise, stamped 0.005 s late:
  // timestamp association pairs every pose, and after alignment the ATE is the
  // noise (RMSE about sqrt(3) cm), far below the unaligned error.
  const auto ref = random_trajectory(40, 11);
  const Transform S = make_transform(rotation_from_rpy(0.0, 0.1, -0.6), {2.0, 1.0, 0.0});
  std::mt19937 rng(12);
  std::normal_distribution<double> n(0.0, 0.01);
  std::vector<Transform> est;
  std::vector<double> ref_t, est_t;
  for (std::size_t i = 0; i < ref.size(); ++i) {
    Transform T = S * ref[i];
    T.translation() += Eigen::Vector3d(n(rng), n(rng), n(rng));
    est.push_back(T);
    ref_t.push_back(0.1 * static_cast<double>(i));
    est_t.push_back(0.1 * static_cast<double>(i) + 0.005);
  }
  TrajectoryErrorParams p;
  p.association = Association::kTimestamp;
  p.alignment = Alignment::kSe3;
  const auto r = trajectory_error(est, est_t, ref, ref_t, p);
  EXPECT_EQ(r.pairs.size(), 40u);
  EXPECT_NEAR(r.ate_trans.rmse, std::sqrt(3.0) * 0.01, 0.006);
  p.alignment = Alignment::kNone;
  EXPECT_GT(trajectory_error(est, est_t, ref, ref_t, p).ate_trans.rmse, 1.0);
  p.max_time_diff = 0.001;  // stamps 5 ms apart no longer pair up
  EXPECT_THROW(trajectory_error(est, est_t, ref, ref_t, p), InvalidArgument);
}

}  // namespace
}  // namespace rescuemap
