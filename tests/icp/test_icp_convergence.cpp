// The stopping rules and the self-tuning robust kernels: the same scene at
// four scales (mm to hundreds of metres) converges with the default rules, the
// report names the rule that stopped the loop, and a kernel without a fixed
// scale follows the residuals.

#include <cmath>
#include <map>
#include <numbers>
#include <random>
#include <vector>

#include <gtest/gtest.h>

#include "rescuemap/core/error.hpp"
#include "rescuemap/core/rotation.hpp"
#include "rescuemap/core/transform.hpp"
#include "rescuemap/icp/icp.hpp"
#include "rescuemap/search/kdtree.hpp"

namespace rescuemap::convergence_tests {
namespace {

// Floor, two walls and a box, sampled randomly in a 2 x 1.5 m room, times `scale`.
std::vector<Point3f> room(std::mt19937_64& rng, int n, double scale) {
  std::uniform_real_distribution<double> u(0.0, 1.0);
  std::vector<Point3f> pts;
  for (int i = 0; i < n; ++i) {
    const double a = u(rng) * 2.0, b = u(rng) * 1.5;
    Eigen::Vector3d p;
    switch (i % 5) {
      case 0: p = {a, b, 0.0}; break;
      case 1: p = {a, 0.0, b * 0.8}; break;
      case 2: p = {0.0, b, a * 0.6}; break;
      case 3: p = {0.8 + 0.4 * u(rng), 0.5 + 0.4 * u(rng), 0.4}; break;
      default: p = {0.8, 0.5 + 0.4 * u(rng), 0.4 * u(rng)}; break;
    }
    pts.push_back((p * scale).cast<float>());
  }
  return pts;
}

struct Scene {
  std::vector<Point3f> target, source;
  Transform T_true;
  KdTree index;
  RegistrationTarget view() const {
    RegistrationTarget t;
    t.index = &index;
    t.points = target;
    return t;
  }
};

// The source: another sampling of the same room seen from T_true, optionally
// with a share of outliers (uniform in the room's box).
void make_scene(Scene& s, double scale, std::uint64_t seed, double outliers = 0.0,
                const Eigen::Vector3d& t = Eigen::Vector3d(0.10, -0.06, 0.03)) {
  std::mt19937_64 rng(seed);
  s.target = room(rng, 15000, scale);
  s.T_true = make_transform(rotation_from_rpy(0.03, -0.02, 0.07), t * scale);
  const Transform inv = s.T_true.inverse();
  std::uniform_real_distribution<double> u(0.0, 1.0);
  for (const auto& p : room(rng, 5000, scale)) {
    Eigen::Vector3d q = p.cast<double>();
    if (u(rng) < outliers) q = Eigen::Vector3d(2.0 * u(rng), 1.5 * u(rng), 1.2 * u(rng)) * scale;
    s.source.push_back((inv * q).cast<float>());
  }
  s.index.build(s.target);
}

double angle_deg(const Transform& a, const Transform& b) {
  return rotation_angle(a.inverse() * b) * 180.0 / std::numbers::pi;
}
double trans(const Transform& a, const Transform& b) { return (a.translation() - b.translation()).norm(); }

TEST(IcpConvergence, DefaultRulesConvergeOnEveryScale) {
  std::map<MinimizerKind, std::vector<double>> errors;  // rotation error per scale
  for (double scale : {1e-3, 1e-2, 1.0, 100.0}) {
    Scene s;
    make_scene(s, scale, 21);
    for (MinimizerKind k : {MinimizerKind::kSvd, MinimizerKind::kGicp}) {
      IcpParams p;  // default stopping rules, distances in the scene's unit
      p.minimizer = k;
      p.max_dist = 0.3 * scale;
      p.max_iterations = 200;
      const IcpResult r = icp(s.view(), s.source, Transform::Identity(), p);
      const std::string what = minimizer_name(k) + " scale " + std::to_string(scale);
      EXPECT_TRUE(r.converged) << what;
      EXPECT_TRUE(r.stop == IcpStop::kRelativeMse || r.stop == IcpStop::kIncrement) << what << " " << icp_stop_name(r.stop);
      EXPECT_LT(r.iterations, 200) << what;
      // Point-to-point keeps the bias of the random sampling (measured 0.11°), GICP does not.
      EXPECT_LT(angle_deg(r.T_target_source, s.T_true), k == MinimizerKind::kGicp ? 0.02 : 0.2) << what;
      EXPECT_LT(trans(r.T_target_source, s.T_true), 0.005 * scale) << what;
      errors[k].push_back(angle_deg(r.T_target_source, s.T_true));
    }
  }
  // Scale-free: the same problem in other units ends at the same answer.
  for (const auto& [k, e] : errors)
    for (double v : e) EXPECT_NEAR(v, e.front(), 0.01) << minimizer_name(k);
}

TEST(IcpConvergence, TheAbsoluteRuleAloneStopsEarlyOnSmallScales) {
  // The thesis's |ΔMSE| < 1e-8 m² (the old default) on a mm-scale room: the MSE
  // itself is below 1e-8 m², so the rule fires on the first test.
  Scene s;
  make_scene(s, 1e-3, 22);
  IcpParams p;
  p.max_dist = 0.3e-3;
  p.max_iterations = 200;
  p.relative_mse = 0.0;
  p.rotation_eps = 0.0;
  p.epsilon = 1e-8;
  const IcpResult r = icp(s.view(), s.source, Transform::Identity(), p);
  EXPECT_TRUE(r.converged);
  EXPECT_EQ(r.stop, IcpStop::kAbsoluteMse);
  EXPECT_EQ(r.iterations, 2);
  EXPECT_GT(angle_deg(r.T_target_source, s.T_true), 0.5);
}

TEST(IcpConvergence, TheReportNamesTheRuleThatStopped) {
  Scene s;
  make_scene(s, 1.0, 23);
  IcpParams p;
  p.max_dist = 0.3;
  p.max_iterations = 300;
  p.relative_mse = 0.0;
  p.rotation_eps = 0.0;
  p.epsilon = 0.0;
  IcpResult r = icp(s.view(), s.source, Transform::Identity(), p);
  EXPECT_FALSE(r.converged);
  EXPECT_EQ(r.stop, IcpStop::kMaxIterations);
  EXPECT_EQ(r.iterations, 300);
  p.rotation_eps = 1e-5;
  r = icp(s.view(), s.source, Transform::Identity(), p);
  EXPECT_TRUE(r.converged);
  EXPECT_EQ(r.stop, IcpStop::kIncrement);
  EXPECT_LT(r.iterations, 300);
  p.rotation_eps = 0.0;
  p.relative_mse = 1e-4;
  r = icp(s.view(), s.source, Transform::Identity(), p);
  EXPECT_EQ(r.stop, IcpStop::kRelativeMse);
  EXPECT_EQ(icp_stop_name(r.stop), "relative-mse");
  // A fixed translation bound: 10 m of slack never holds the rule back, the rotation decides.
  p.relative_mse = 0.0;
  p.rotation_eps = 1e-5;
  p.translation_eps = 10.0;
  EXPECT_EQ(icp(s.view(), s.source, Transform::Identity(), p).stop, IcpStop::kIncrement);
}

TEST(IcpConvergence, EstimatedKernelScaleRejectsOutliersOnEveryScale) {
  for (double scale : {1e-3, 1.0, 100.0}) {
    Scene s;
    make_scene(s, scale, 24, 0.3);
    for (RobustKernel kernel : {RobustKernel::kHuber, RobustKernel::kGemanMcClure}) {
      IcpParams p;
      p.max_dist = 0.3 * scale;
      p.max_iterations = 200;
      p.kernel = kernel;  // kernel_scale 0: estimated from the residuals
      p.trace = true;
      const IcpResult r = icp(s.view(), s.source, Transform::Identity(), p);
      const std::string what = robust_kernel_name(kernel) + " scale " + std::to_string(scale);
      EXPECT_TRUE(r.converged) << what;
      // 30 % outliers: Huber keeps some of their pull, more at its 95 %-efficiency constant 1.345σ̂
      // (measured 0.19° with GCC's build, 0.205° with Clang's; Geman-McClure 0.08°) at every scale.
      EXPECT_LT(angle_deg(r.T_target_source, s.T_true), 0.25) << what;
      EXPECT_LT(trans(r.T_target_source, s.T_true), 0.01 * scale) << what;
      // The scale follows the residuals: it shrinks as the clouds align.
      ASSERT_GE(r.trace.size(), 3u);
      EXPECT_LT(r.trace.back().kernel_scale, 0.5 * r.trace.front().kernel_scale) << what;
      EXPECT_GT(r.trace.back().kernel_scale, 0.0) << what;
    }
  }
}

TEST(IcpConvergence, EstimatedScaleMovesWhereAFixedSmallScaleStalls) {
  // 0.5 m apart with a 1 m correspondence distance: a fixed 1 cm
  // Geman-McClure scale lets only the pairs that already fit count, so the
  // estimate barely moves (the LiDAR pair with 5 cm); the estimated
  // scale starts wide (about the offset) and narrows with the alignment.
  Scene s;
  make_scene(s, 1.0, 25, 0.0, Eigen::Vector3d(0.4, -0.3, 0.0));
  for (MinimizerKind k : {MinimizerKind::kSvd, MinimizerKind::kGicp}) {
    IcpParams p;
    p.minimizer = k;
    p.max_dist = 1.0;
    p.max_iterations = 300;
    p.kernel = RobustKernel::kGemanMcClure;
    const IcpResult adaptive = icp(s.view(), s.source, Transform::Identity(), p);
    p.kernel_scale = 0.01;
    const IcpResult fixed = icp(s.view(), s.source, Transform::Identity(), p);
    EXPECT_TRUE(adaptive.converged) << minimizer_name(k);
    EXPECT_LT(trans(adaptive.T_target_source, s.T_true), 0.005) << minimizer_name(k);
    if (k == MinimizerKind::kSvd) {
      // Point-to-point with the fixed scale stays near the start (measured 0.48 m off).
      EXPECT_GT(trans(fixed.T_target_source, s.T_true), 0.1);
    } else {
      // GICP's kernel sees the Mahalanobis (plane) distance, not the 0.5 m
      // offset along the walls, so a fixed 1 cm scale does not stall it (with
      // the Euclidean residual it took 168 iterations; measured now 14).
      EXPECT_TRUE(fixed.converged);
      EXPECT_LT(trans(fixed.T_target_source, s.T_true), 0.005);
    }
  }
}

TEST(IcpConvergence, GicpKernelWeighsThePlaneDistanceNotTheSamplingOffset) {
  // Two random samplings of the same noise-free planes: the pairs are a
  // sampling offset apart along the surface (mm to cm) but on it. GICP's
  // kernel residual is the Mahalanobis distance in metres (about the distance
  // along the normal), so its estimated scale ends far below the point-to-point
  // one, which sees the whole Euclidean offset. With the Euclidean residual
  // (before, issue 13) both ended at the same scale and Geman-McClure weighed
  // GICP's pairs by how the scans happened to sample the walls.
  Scene s;
  make_scene(s, 1.0, 26);
  double final_scale[2] = {0.0, 0.0};
  int idx = 0;
  for (MinimizerKind k : {MinimizerKind::kSvd, MinimizerKind::kGicp}) {
    IcpParams p;
    p.minimizer = k;
    p.max_dist = 0.3;
    p.max_iterations = 200;
    p.kernel = RobustKernel::kGemanMcClure;
    p.trace = true;
    const IcpResult r = icp(s.view(), s.source, Transform::Identity(), p);
    EXPECT_TRUE(r.converged) << minimizer_name(k);
    EXPECT_LT(trans(r.T_target_source, s.T_true), 0.005) << minimizer_name(k);
    ASSERT_FALSE(r.trace.empty());
    final_scale[idx++] = r.trace.back().kernel_scale;
  }
  EXPECT_GT(final_scale[1], 0.0);
  EXPECT_LT(final_scale[1], 0.2 * final_scale[0]) << final_scale[1] << " vs " << final_scale[0];
}

TEST(IcpConvergence, BadStoppingParametersAreRejected) {
  IcpParams p;
  p.relative_mse = -1.0;
  EXPECT_THROW(p.validate(), InvalidArgument);
  p = IcpParams{};
  p.rotation_eps = 2.0;
  EXPECT_THROW(p.validate(), InvalidArgument);
  p = IcpParams{};
  p.kernel_scale = -0.1;
  EXPECT_THROW(p.validate(), InvalidArgument);
  p = IcpParams{};
  p.covariance.k = 1;
  EXPECT_THROW(p.validate(), InvalidArgument);
}

}  // namespace
}  // namespace rescuemap::convergence_tests
