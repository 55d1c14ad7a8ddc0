// ICP on the 3DTK example scans: scan001 -> scan000 from the .pose guess must
// fit at least as well as the 2009 slam6D .frames reference.

#include <gtest/gtest.h>

#include "common/test_data.hpp"
#include "icp_data_util.hpp"
#include "rescuemap/io/pose_io.hpp"

namespace rescuemap {
namespace {

using namespace rescuemap::testing;

std::vector<Point3f> scan(const std::string& name, std::size_t step) {
  ReadOptions ro;
  ro.min_range = 0.48;
  ro.max_range = 30.0;
  return every_nth(read_cloud(data_dir() / "3dtk_dat" / (name + ".3d"), ro).points, step);
}

TEST(Icp3dtk, Scan001ToScan000NoWorseThanReferenceFrames) {
  REQUIRE_DATA("3dtk_dat/scan001.3d");
  const OwnedTarget target = make_target(scan("scan000", 1));
  const std::vector<Point3f> source = scan("scan001", 2);
  const Transform T_init = read_pose(data_dir() / "3dtk_dat/scan000.pose").inverse() *
                           read_pose(data_dir() / "3dtk_dat/scan001.pose");
  const Transform T_ref = read_pose(data_dir() / "3dtk_dat/reference_frames_2009/scan000.frames").inverse() *
                          read_pose(data_dir() / "3dtk_dat/reference_frames_2009/scan001.frames");
  // 10 cm (the scans are 1.6 m apart, the .pose guess is within 1 deg / 2 cm of
  // the reference): point-to-point ICP minimises the MSE of the pairs, and a
  // tighter distance keeps it from trading the median for far pairs.
  IcpParams p;
  p.max_dist = 0.10;
  p.max_iterations = 100;
  p.epsilon = 1e-10;
  p.threads = 2;
  for (MinimizerKind k : {MinimizerKind::kSvd, MinimizerKind::kDualQuaternion}) {
    p.minimizer = k;
    const IcpResult r = icp(target.view(), source, T_init, p);
    const double med_icp = median_nn(target, source, r.T_target_source);
    const double med_ref = median_nn(target, source, T_ref);
    const double med_init = median_nn(target, source, T_init);
    EXPECT_LE(med_icp, med_ref) << minimizer_name(k);
    EXPECT_LT(med_ref, 0.035);  // the data README: 2.9 cm
    EXPECT_LT(med_icp, med_init);
    EXPECT_GT(r.inlier_ratio, 0.7);
    // The reference is not ground truth, but both should be close.
    EXPECT_LT(angle_deg(r.T_target_source, T_ref), 1.0);
    EXPECT_LT(trans_m(r.T_target_source, T_ref), 0.05);
  }
}

// Partial overlap (scan000 sees what scan001 does not) makes the two directions
// different problems; each must still reach one answer from perturbed starts,
// and the two answers must be mutually consistent to within a degree.
TEST(Icp3dtk, PerturbedStartsAgreeInBothDirections) {
  REQUIRE_DATA("3dtk_dat/scan001.3d");
  const OwnedTarget t0 = make_target(scan("scan000", 2));
  const OwnedTarget t1 = make_target(scan("scan001", 2));
  const Transform T_init = read_pose(data_dir() / "3dtk_dat/scan000.pose").inverse() *
                           read_pose(data_dir() / "3dtk_dat/scan001.pose");
  // Coarse to fine (SYSTEM.md §6): 0.5 m shrinking by 0.9 per iteration down to
  // 5 cm. With a fixed 10 cm the pair has two minima 0.1-0.23° apart (RMSE 4.0016
  // vs 3.9981 cm) and which one a start falls into depends on the last bits of
  // the arithmetic (GCC and clang builds differed); the schedule removes that.
  IcpParams p;
  p.max_dist = 0.5;
  p.shrink = 0.9;
  p.min_dist = 0.05;
  p.max_iterations = 300;
  p.epsilon = 1e-13;
  p.threads = 2;
  std::mt19937_64 rng(5);
  std::vector<Transform> fwd, bwd;
  for (int start = 0; start < 2; ++start) {
    fwd.push_back(icp(t0.view(), t1.points, perturbed(T_init, centroid(t1.points), 1.0, 0.02, rng), p).T_target_source);
    bwd.push_back(
        icp(t1.view(), t0.points, perturbed(T_init.inverse(), centroid(t0.points), 1.0, 0.02, rng), p).T_target_source);
  }
  EXPECT_LT(angle_deg(fwd[0], fwd[1]), 0.05);
  EXPECT_LT(trans_m(fwd[0], fwd[1]), 0.005);
  // scan000 -> scan001 is the weaker problem (scan000 sees more that scan001
  // lacks): measured 0.17 deg / 0.5 cm between two starts.
  EXPECT_LT(angle_deg(bwd[0], bwd[1]), 0.5);
  EXPECT_LT(trans_m(bwd[0], bwd[1]), 0.02);
  // The two directions are different problems under partial overlap; measured
  // 1.03° / 3.2 cm apart (clang ASan build), so the bound is 1.5° / 10 cm.
  EXPECT_LT(angle_deg(fwd[0], bwd[0].inverse()), 1.5);
  EXPECT_LT(trans_m(fwd[0], bwd[0].inverse()), 0.1);
}


// Issue 13: Geman-McClure with the estimated scale (no kernel_scale) from the
// .pose guess converges and ends within the bound the no-kernel run meets
// (1° / 5 cm of the 2009 frames), with every minimiser. Before the tuning
// constant (c = 3.85 σ̂), the Mahalanobis residual for GICP and the cycle-proof
// relative rule: svd ran out of its 100 iterations, GICP drifted 3.1° / 5.2 cm
// from the frames (docs/icp.md, "Robust kernels whose scale follows the data").
TEST(Icp3dtk, GemanMcClureWithEstimatedScaleConvergesFromThePoseGuess) {
  REQUIRE_DATA("3dtk_dat/scan001.3d");
  OwnedTarget target = make_target(scan("scan000", 1));
  const std::vector<Point3f> source = scan("scan001", 1);
  NormalParams np;
  np.threads = 2;
  const std::vector<Point3f> normals = estimate_normals(target.points, *target.index, np);
  const Transform T_init = read_pose(data_dir() / "3dtk_dat/scan000.pose").inverse() *
                           read_pose(data_dir() / "3dtk_dat/scan001.pose");
  const Transform T_ref = read_pose(data_dir() / "3dtk_dat/reference_frames_2009/scan000.frames").inverse() *
                          read_pose(data_dir() / "3dtk_dat/reference_frames_2009/scan001.frames");
  for (MinimizerKind k : {MinimizerKind::kSvd, MinimizerKind::kPointToPlane, MinimizerKind::kGicp}) {
    RegistrationTarget view = target.view();
    view.normals = normals;
    IcpParams p;  // default stopping rules, kernel_scale 0 = estimated
    p.minimizer = k;
    p.max_dist = 0.25;
    p.max_iterations = 100;
    p.threads = 2;
    const IcpResult plain = icp(view, source, T_init, p);
    p.kernel = RobustKernel::kGemanMcClure;
    const IcpResult gm = icp(view, source, T_init, p);
    const std::string what = minimizer_name(k);
    EXPECT_TRUE(plain.converged) << what;
    EXPECT_TRUE(gm.converged) << what << ": " << icp_stop_name(gm.stop) << " after " << gm.iterations;
    // The no-kernel run's bound (Scan001ToScan000NoWorseThanReferenceFrames) holds for both.
    EXPECT_LT(angle_deg(plain.T_target_source, T_ref), 1.0) << what;
    EXPECT_LT(trans_m(plain.T_target_source, T_ref), 0.05) << what;
    // Measured: svd 0.29° / 1.2 cm, plane 0.18° / 1.4 cm, GICP 0.11° / 2.1 cm.
    EXPECT_LT(angle_deg(gm.T_target_source, T_ref), 1.0) << what;
    EXPECT_LT(trans_m(gm.T_target_source, T_ref), 0.05) << what;
    // And it fits as well: the median pair distance no worse than without a kernel.
    EXPECT_LE(median_nn(target, source, gm.T_target_source), median_nn(target, source, plain.T_target_source) + 1e-3)
        << what;
  }
}

}  // namespace
}  // namespace rescuemap
