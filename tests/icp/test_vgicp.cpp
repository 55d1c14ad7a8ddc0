// VGICP (voxel_gaussians.hpp): the cubes' distributions against their definition
// (Koide et al. 2021 eq. 9-10) computed by brute force, incremental additions against
// one-shot, and the registration on a noise-free scene at two scales and against GICP.

#include <cmath>
#include <map>
#include <numbers>
#include <random>
#include <tuple>
#include <vector>

#include <gtest/gtest.h>

#include "rescuemap/core/error.hpp"
#include "rescuemap/core/rotation.hpp"
#include "rescuemap/icp/covariances.hpp"
#include "rescuemap/icp/icp.hpp"
#include "rescuemap/icp/voxel_gaussians.hpp"
#include "rescuemap/search/kdtree.hpp"
#include "icp/planes_scene.hpp"

namespace rescuemap::vgicp_tests {
namespace {

std::vector<Point3f> random_points(std::mt19937_64& rng, std::size_t n, float extent) {
  std::uniform_real_distribution<float> u(-extent, extent);
  std::vector<Point3f> pts(n);
  for (auto& p : pts) p = Point3f(u(rng), u(rng), u(rng));
  return pts;
}

std::vector<Covariance3f> random_covariances(std::mt19937_64& rng, std::size_t n) {
  std::normal_distribution<float> g(0.0f, 1.0f);
  std::vector<Covariance3f> c(n);
  for (auto& m : c) {
    Eigen::Matrix3f a;
    for (int k = 0; k < 9; ++k) a.data()[k] = g(rng);
    m = a * a.transpose() + 0.1f * Covariance3f::Identity();
  }
  return c;
}

TEST(VoxelGaussians, CubesHoldTheMeanPointAndTheMeanCovarianceOfTheirPoints) {
  std::mt19937_64 rng(5);
  const double res = 0.5;
  const std::vector<Point3f> pts = random_points(rng, 5000, 2.0f);
  const std::vector<Covariance3f> covs = random_covariances(rng, pts.size());
  // Brute force: group by cube.
  std::map<std::tuple<long, long, long>, std::vector<std::size_t>> groups;
  for (std::size_t i = 0; i < pts.size(); ++i)
    groups[{static_cast<long>(std::floor(pts[i].x() / res)), static_cast<long>(std::floor(pts[i].y() / res)),
            static_cast<long>(std::floor(pts[i].z() / res))}]
        .push_back(i);
  VoxelGaussians cubes(res);
  // In three parts: the cubes absorb each part's points as one add() of all would.
  const std::size_t a = 1000, b = 3200;
  cubes.add(std::span(pts).subspan(0, a), std::span(covs).subspan(0, a));
  cubes.add(std::span(pts).subspan(a, b - a), std::span(covs).subspan(a, b - a));
  cubes.add(std::span(pts).subspan(b), std::span(covs).subspan(b));
  ASSERT_EQ(cubes.size(), groups.size());
  std::size_t total = 0;
  for (const auto& [key, members] : groups) {
    Eigen::Vector3d m = Eigen::Vector3d::Zero();
    Eigen::Matrix3d c = Eigen::Matrix3d::Zero();
    for (const std::size_t i : members) {
      m += pts[i].cast<double>();
      c += covs[i].cast<double>();
    }
    m /= static_cast<double>(members.size());
    c /= static_cast<double>(members.size());
    // The cube whose mean is nearest to the expected mean holds it.
    std::size_t best = 0;
    for (std::size_t e = 1; e < cubes.size(); ++e)
      if ((cubes.means()[e].cast<double>() - m).squaredNorm() < (cubes.means()[best].cast<double>() - m).squaredNorm())
        best = e;
    EXPECT_LT((cubes.means()[best].cast<double>() - m).norm(), 1e-5);
    EXPECT_LT((cubes.covariances()[best].cast<double>() - c).norm(), 1e-4 * c.norm());
    EXPECT_EQ(cubes.counts()[best], members.size());
    total += cubes.counts()[best];
  }
  EXPECT_EQ(total, pts.size());
  const RegistrationTarget& t = cubes.target();
  EXPECT_EQ(t.points.size(), cubes.size());
  EXPECT_EQ(t.covariances.size(), cubes.size());
  EXPECT_EQ(t.min_match_dist, res);
  EXPECT_EQ(t.index->size(), cubes.size());
  cubes.clear();
  EXPECT_EQ(cubes.size(), 0u);
  EXPECT_THROW(cubes.target(), InvalidArgument);
  EXPECT_THROW(cubes.add(pts, std::span(covs).subspan(1)), InvalidArgument);
  EXPECT_THROW(VoxelGaussians(0.0), InvalidArgument);
  EXPECT_THROW(VoxelGaussians(-1.0), InvalidArgument);
}

TEST(VoxelGaussians, DerivedResolutionIsTheKthNeighbourDistance) {
  // A square grid of spacing h: the 5th neighbour (itself, 4 at h) lies at h.
  std::vector<Point3f> grid;
  const float h = 0.03f;
  for (int x = 0; x < 40; ++x)
    for (int y = 0; y < 40; ++y) grid.emplace_back(h * static_cast<float>(x), h * static_cast<float>(y), 0.0f);
  KdTree tree;
  tree.build(grid);
  EXPECT_NEAR(vgicp_resolution_for(grid, tree, 5), h, 1e-6);
  EXPECT_NEAR(vgicp_resolution_for(grid, tree, 9), h * std::sqrt(2.0f), 1e-6);  // 4 more at h·√2
  EXPECT_THROW(vgicp_resolution_for(std::span(grid).subspan(0, 1), tree, 5), InvalidArgument);
}

using Scene = test_scenes::PlanesScene;
void make_scene(Scene& s, std::uint64_t seed, double scale) { test_scenes::fill_planes_scene(s, seed, scale); }

// On a metre and a millimetre scale (the derived cube edge and the loop's floor follow
// the data): VGICP recovers the truth about as GICP does, and its cubes, given the
// target's own covariances, give the same pose as cubes built inside icp().
TEST(Vgicp, RecoversTheTruthOnTwoScalesLikeGicp) {
  for (const double scale : {1.0, 1e-3}) {
    Scene s;
    make_scene(s, 21, scale);
    IcpParams p;
    p.minimizer = MinimizerKind::kVgicp;
    p.max_dist = 0.3 * scale;
    p.max_iterations = 60;
    RegistrationTarget t;
    t.index = &s.index;
    t.points = s.target;
    const IcpResult r = icp(t, s.source, Transform::Identity(), p);
    EXPECT_TRUE(r.converged) << r.failure << " scale " << scale;
    const double rot = rotation_angle(r.T_target_source.inverse() * s.T_true) * 180.0 / std::numbers::pi;
    const double trans = (r.T_target_source.translation() - s.T_true.translation()).norm();
    EXPECT_LT(rot, 0.1) << "scale " << scale;
    EXPECT_LT(trans, 0.003 * scale) << "scale " << scale;
    IcpParams g = p;
    g.minimizer = MinimizerKind::kGicp;
    const IcpResult rg = icp(t, s.source, Transform::Identity(), g);
    const double trans_g = (rg.T_target_source.translation() - s.T_true.translation()).norm();
    EXPECT_LT(trans, 3.0 * trans_g + 5e-4 * scale) << "scale " << scale;  // same league as GICP

    // The cubes as a caller keeps them (the map store): the same pose.
    const std::vector<Covariance3f> tc = estimate_covariances(s.target, s.index, p.covariance);
    const std::vector<Covariance3f> sc = estimate_covariances(s.source, p.covariance);
    VoxelGaussians cubes(vgicp_resolution_for(s.target, s.index, p.covariance.k));
    cubes.add(s.target, tc);
    const IcpResult kept = icp(cubes.target(), s.source, sc, Transform::Identity(), p);
    EXPECT_LT((kept.T_target_source.matrix() - r.T_target_source.matrix()).norm(), 1e-9 + 1e-6 * scale);
    // GICP against the cubes' target is VGICP (the same loop and step).
    g.minimizer = MinimizerKind::kGicp;
    const IcpResult as_gicp = icp(cubes.target(), s.source, sc, Transform::Identity(), g);
    EXPECT_EQ(as_gicp.T_target_source.matrix(), kept.T_target_source.matrix());
  }
}

TEST(Vgicp, FixedResolutionIsUsedAndBadValuesAreRefused) {
  Scene s;
  make_scene(s, 22, 1.0);
  IcpParams p;
  p.minimizer = MinimizerKind::kVgicp;
  p.max_dist = 0.3;
  p.vgicp_resolution = 0.2;
  RegistrationTarget t;
  t.index = &s.index;
  t.points = s.target;
  const IcpResult r = icp(t, s.source, Transform::Identity(), p);
  EXPECT_TRUE(r.converged) << r.failure;
  EXPECT_LT((r.T_target_source.translation() - s.T_true.translation()).norm(), 0.005);
  p.vgicp_resolution = -1.0;
  EXPECT_THROW(icp(t, s.source, Transform::Identity(), p), InvalidArgument);
  EXPECT_EQ(minimizer_from_name("vgicp"), MinimizerKind::kVgicp);
  EXPECT_EQ(minimizer_name(MinimizerKind::kVgicp), "vgicp");
}

}  // namespace
}  // namespace rescuemap::vgicp_tests
