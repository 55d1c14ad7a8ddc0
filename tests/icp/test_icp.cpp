// The ICP loop on synthetic scenes with a known transform.

#include <cmath>
#include <numbers>
#include <random>
#include <vector>

#include <gtest/gtest.h>

#include "rescuemap/core/error.hpp"
#include "rescuemap/core/rotation.hpp"
#include "rescuemap/core/transform.hpp"
#include "rescuemap/icp/icp.hpp"
#include "rescuemap/icp/normals.hpp"
#include "rescuemap/search/factory.hpp"

namespace rescuemap {
namespace {

// A room-like scene: floor, two walls and a box, sampled randomly (metres).
std::vector<Point3f> make_scene(std::mt19937_64& rng, int n) {
  std::uniform_real_distribution<float> u(0.0f, 1.0f);
  std::vector<Point3f> pts;
  for (int i = 0; i < n; ++i) {
    const float a = u(rng) * 2.0f, b = u(rng) * 1.5f;
    switch (i % 5) {
      case 0: pts.emplace_back(a, b, 0.0f); break;            // floor
      case 1: pts.emplace_back(a, 0.0f, b * 0.8f); break;     // wall y = 0
      case 2: pts.emplace_back(0.0f, b, a * 0.6f); break;     // wall x = 0
      case 3: pts.emplace_back(0.8f + 0.4f * u(rng), 0.5f + 0.4f * u(rng), 0.4f); break;  // box top
      default: pts.emplace_back(0.8f, 0.5f + 0.4f * u(rng), 0.4f * u(rng)); break;        // box side
    }
  }
  return pts;
}

struct Scene {
  std::vector<Point3f> target, source;
  Transform T_true;  // T_target_source
  std::unique_ptr<NearestNeighborIndex> index;
  std::vector<Point3f> normals;
};

Scene make_case(std::uint64_t seed, const std::string& backend = "kdtree") {
  std::mt19937_64 rng(seed);
  Scene s;
  s.target = make_scene(rng, 20000);  // about 2.5 cm spacing
  s.T_true = make_transform(rotation_from_rpy(0.03, -0.02, 0.08), Eigen::Vector3d(0.12, -0.07, 0.03));
  // The source is a different sampling of the same scene, seen from the moved sensor.
  const std::vector<Point3f> other = make_scene(rng, 5000);
  const Transform inv = s.T_true.inverse();
  for (const auto& p : other) s.source.push_back((inv * p.cast<double>()).cast<float>());
  s.index = make_nn_index(backend);
  s.index->build(s.target);
  NormalParams np;
  np.k = 12;
  s.normals = estimate_normals(s.target, *s.index, np);
  return s;
}

RegistrationTarget target_of(const Scene& s) {
  RegistrationTarget t;
  t.index = s.index.get();
  t.points = s.target;
  t.normals = s.normals;
  return t;
}

double angle_err_deg(const Transform& a, const Transform& b) {
  return rotation_angle(a.inverse() * b) * 180.0 / std::numbers::pi;
}
double trans_err(const Transform& a, const Transform& b) { return (a.translation() - b.translation()).norm(); }

TEST(Icp, EveryMinimizerRecoversSyntheticTransform) {
  const Scene s = make_case(1);
  for (const char* name : {"svd", "ortho", "quat", "dualquat", "plane", "gicp"}) {
    IcpParams p;
    p.minimizer = minimizer_from_name(name);
    p.max_dist = 0.5;
    p.shrink = 0.8;
    p.min_dist = 0.05;
    p.max_iterations = 100;
    p.epsilon = 1e-12;
    const IcpResult r = icp(target_of(s), s.source, Transform::Identity(), p);
    EXPECT_TRUE(r.converged) << name << " " << r.failure;
    EXPECT_TRUE(r.failure.empty()) << name;
    // Random sampling of the same surfaces: residual a few mm, pose error well below.
    EXPECT_LT(angle_err_deg(r.T_target_source, s.T_true), 0.2) << name;
    EXPECT_LT(trans_err(r.T_target_source, s.T_true), 0.005) << name;
    EXPECT_GT(r.inlier_ratio, 0.95) << name;
    EXPECT_LT(r.rmse, 0.03) << name;
  }
}

TEST(Icp, ClosedFormMinimizersAgreeInTheLoop) {
  const Scene s = make_case(2);
  IcpParams p;
  p.max_dist = 0.5;
  p.max_iterations = 200;
  p.epsilon = 0.0;  // run all iterations: the four solve the same problem each step
  p.relative_mse = 0.0;
  p.rotation_eps = 0.0;
  p.max_iterations = 30;
  const IcpResult ref = icp(target_of(s), s.source, Transform::Identity(), p);
  for (MinimizerKind k : {MinimizerKind::kHornOrthonormal, MinimizerKind::kHornQuaternion,
                          MinimizerKind::kDualQuaternion}) {
    p.minimizer = k;
    const IcpResult r = icp(target_of(s), s.source, Transform::Identity(), p);
    EXPECT_LT((r.T_target_source.matrix() - ref.T_target_source.matrix()).cwiseAbs().maxCoeff(), 1e-6)
        << minimizer_name(k);
  }
}

TEST(Icp, IdenticalResultsForOneAndTwoThreads) {
  const Scene s = make_case(3);
  for (const char* name : {"svd", "plane"}) {
    IcpParams p;
    p.minimizer = minimizer_from_name(name);
    p.max_dist = 0.4;
    p.kernel = RobustKernel::kHuber;
    p.kernel_scale = 0.02;
    p.threads = 1;
    p.trace = true;
    const IcpResult a = icp(target_of(s), s.source, Transform::Identity(), p);
    p.threads = 2;
    const IcpResult b = icp(target_of(s), s.source, Transform::Identity(), p);
    EXPECT_EQ(a.iterations, b.iterations);
    EXPECT_EQ(a.inliers, b.inliers);
    EXPECT_EQ(a.rmse, b.rmse);
    EXPECT_TRUE(a.T_target_source.matrix() == b.T_target_source.matrix()) << name;
    ASSERT_EQ(a.trace.size(), b.trace.size());
    for (std::size_t i = 0; i < a.trace.size(); ++i) EXPECT_EQ(a.trace[i].mse, b.trace[i].mse);
  }
}

TEST(Icp, AnyBackendGivesTheSameAnswer) {
  const Scene a = make_case(4, "kdtree");
  const Scene b = make_case(4, "nanoflann");
  IcpParams p;
  p.max_dist = 0.4;
  const IcpResult ra = icp(target_of(a), a.source, Transform::Identity(), p);
  const IcpResult rb = icp(target_of(b), b.source, Transform::Identity(), p);
  EXPECT_EQ(ra.iterations, rb.iterations);
  EXPECT_LT((ra.T_target_source.matrix() - rb.T_target_source.matrix()).cwiseAbs().maxCoeff(), 1e-9);
}

// A map 10 km from its frame origin: points stored relative to RegistrationTarget::origin.
TEST(Icp, FarFromOriginKeepsPrecision) {
  const Scene s = make_case(5);
  IcpParams p;
  p.max_dist = 0.4;
  p.epsilon = 1e-10;
  p.max_iterations = 100;
  const IcpResult near = icp(target_of(s), s.source, Transform::Identity(), p);
  RegistrationTarget far = target_of(s);
  const Eigen::Vector3d offset(10000.0, -7000.0, 250.0);
  far.origin = offset;  // the same target points, now meaning origin + p
  Transform T_init = Transform::Identity();
  T_init.translation() = offset;
  const IcpResult r = icp(far, s.source, T_init, p);
  EXPECT_TRUE(near.converged);
  EXPECT_TRUE(r.converged);
  EXPECT_EQ(r.iterations, near.iterations);
  EXPECT_LT(angle_err_deg(r.T_target_source, near.T_target_source), 1e-9);
  EXPECT_LT((r.T_target_source.translation() - offset - near.T_target_source.translation()).norm(), 1e-9);
  EXPECT_LT(trans_err(r.T_target_source, Eigen::Translation3d(offset) * s.T_true), 0.005);
}

TEST(Icp, TraceAndStopCriteria) {
  const Scene s = make_case(6);
  IcpParams p;
  p.max_dist = 0.4;
  p.max_iterations = 3;
  p.epsilon = 0.0;
  p.relative_mse = 0.0;
  p.rotation_eps = 0.0;
  p.trace = true;
  const IcpResult r = icp(target_of(s), s.source, Transform::Identity(), p);
  EXPECT_FALSE(r.converged);
  EXPECT_EQ(r.iterations, 3);
  ASSERT_EQ(r.trace.size(), 3u);
  EXPECT_EQ(r.trace[0].iteration, 1);
  EXPECT_GT(r.trace[0].mse, r.trace[2].mse);  // the error falls
  // Shrinking schedule: each iteration's distance is max(min_dist, max_dist·shrink^(k−1)).
  p.shrink = 0.5;
  p.min_dist = 0.1;
  p.max_iterations = 5;
  const IcpResult sh = icp(target_of(s), s.source, Transform::Identity(), p);
  ASSERT_EQ(sh.trace.size(), 5u);
  EXPECT_DOUBLE_EQ(sh.trace[0].max_dist, 0.4);
  EXPECT_DOUBLE_EQ(sh.trace[1].max_dist, 0.2);
  EXPECT_DOUBLE_EQ(sh.trace[2].max_dist, 0.1);
  EXPECT_DOUBLE_EQ(sh.trace[4].max_dist, 0.1);
}

TEST(Icp, NoCorrespondencesIsAFailureNotNaN) {
  const Scene s = make_case(7);
  std::vector<Point3f> far_source = s.source;
  for (auto& p : far_source) p += Point3f(100.0f, 0.0f, 0.0f);
  IcpParams p;
  p.max_dist = 0.1;
  const IcpResult r = icp(target_of(s), far_source, Transform::Identity(), p);
  EXPECT_FALSE(r.converged);
  EXPECT_FALSE(r.failure.empty());
  EXPECT_EQ(r.inliers, 0u);
  EXPECT_TRUE(r.T_target_source.matrix().allFinite());
  EXPECT_TRUE(r.T_target_source.isApprox(Transform::Identity()));
}

TEST(Icp, BadInputThrows) {
  const Scene s = make_case(8);
  IcpParams p;
  EXPECT_THROW(icp(target_of(s), {}, Transform::Identity(), p), InvalidArgument);
  RegistrationTarget no_index = target_of(s);
  no_index.index = nullptr;
  EXPECT_THROW(icp(no_index, s.source, Transform::Identity(), p), InvalidArgument);
  RegistrationTarget no_normals = target_of(s);
  no_normals.normals = {};
  p.minimizer = MinimizerKind::kPointToPlane;
  EXPECT_THROW(icp(no_normals, s.source, Transform::Identity(), p), InvalidArgument);
  p = IcpParams{};
  p.shrink = 0.9;  // shrinking without a floor
  EXPECT_THROW(icp(target_of(s), s.source, Transform::Identity(), p), InvalidArgument);
  p = IcpParams{};
  p.max_dist = -1.0;
  try {
    icp(target_of(s), s.source, Transform::Identity(), p);
    FAIL();
  } catch (const InvalidArgument& e) {
    EXPECT_NE(std::string(e.what()).find("max_dist"), std::string::npos);
  }
  p = IcpParams{};
  p.threads = 0;
  EXPECT_THROW(p.validate(), InvalidArgument);
  EXPECT_THROW(minimizer_from_name("lm"), InvalidArgument);
}

TEST(Icp, RobustKernelResistsOutliers) {
  Scene s = make_case(9);
  std::mt19937_64 rng(9);
  std::uniform_real_distribution<float> u(-0.15f, 0.15f);
  // 30 % of the source points displaced by up to 15 cm (clutter near the surfaces).
  for (std::size_t i = 0; i < s.source.size(); i += 3) s.source[i] += Point3f(u(rng), u(rng), u(rng));
  IcpParams p;
  p.max_dist = 0.3;
  p.epsilon = 1e-12;
  p.max_iterations = 100;
  const IcpResult plain = icp(target_of(s), s.source, Transform::Identity(), p);
  p.kernel = RobustKernel::kGemanMcClure;
  p.kernel_scale = 0.02;
  const IcpResult robust = icp(target_of(s), s.source, Transform::Identity(), p);
  EXPECT_LT(trans_err(robust.T_target_source, s.T_true), 0.005);
  EXPECT_LE(trans_err(robust.T_target_source, s.T_true), trans_err(plain.T_target_source, s.T_true));
}

TEST(Normals, PlaneNormalsAndViewpointOrientation) {
  std::vector<Point3f> pts;
  for (int i = 0; i < 20; ++i)
    for (int j = 0; j < 20; ++j) pts.emplace_back(0.1f * i, 0.1f * j, 2.0f);
  auto index = make_nn_index("kdtree");
  index->build(pts);
  NormalParams np;
  np.threads = 2;
  const std::vector<Point3f> n = estimate_normals(pts, *index, np);
  ASSERT_EQ(n.size(), pts.size());
  for (const auto& v : n) EXPECT_NEAR(v.z(), -1.0f, 1e-5f);  // facing the viewpoint at the origin
  np.threads = 1;
  EXPECT_EQ(estimate_normals(pts, *index, np), n);
  // Over a tree of its own: the same normals (an exact index finds the same neighbours).
  EXPECT_EQ(estimate_normals(pts, np), n);
  EXPECT_TRUE(estimate_normals(std::vector<Point3f>{}, np).empty());
  // A line has no normal.
  std::vector<Point3f> line;
  for (int i = 0; i < 30; ++i) line.emplace_back(0.1f * i, 0.0f, 0.0f);
  auto li = make_nn_index("kdtree");
  li->build(line);
  for (const auto& v : estimate_normals(line, *li, np)) EXPECT_EQ(v, Point3f::Zero());
  np.k = 2;
  EXPECT_THROW(np.validate(), InvalidArgument);
}

}  // namespace
}  // namespace rescuemap
