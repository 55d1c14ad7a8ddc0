#include <cmath>
#include <numbers>
#include <random>
#include <vector>

#include <gtest/gtest.h>

#include "rescuemap/core/error.hpp"
#include "rescuemap/core/rotation.hpp"
#include "rescuemap/eval/map_quality.hpp"

namespace rescuemap {
namespace {

// A room corner: floor z = 0 and walls x = 2, y = 2 (4 m x 4 m x 2 m), sampled at
// random with Gaussian noise of sigma metres along each plane's normal, given in
// the map frame. Each call with another seed gives another scan of the same scene.
std::vector<Point3f> corner_points(unsigned seed, int per_plane, double sigma) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-2.0, 2.0), h(0.0, 2.0);
  std::normal_distribution<double> noise(0.0, sigma > 0 ? sigma : 1.0);
  auto nz = [&] { return sigma > 0 ? noise(rng) : 0.0; };
  std::vector<Point3f> pts;
  for (int i = 0; i < per_plane; ++i) {
    pts.emplace_back(static_cast<float>(u(rng)), static_cast<float>(u(rng)), static_cast<float>(nz()));
    pts.emplace_back(static_cast<float>(2.0 + nz()), static_cast<float>(u(rng)), static_cast<float>(h(rng)));
    pts.emplace_back(static_cast<float>(u(rng)), static_cast<float>(2.0 + nz()), static_cast<float>(h(rng)));
  }
  return pts;
}

// Scan i observed from pose T_map_scan: its points expressed in the scan frame.
std::vector<Point3f> to_scan_frame(const std::vector<Point3f>& map_pts, const Transform& T_map_scan) {
  std::vector<Point3f> out = map_pts;
  transform_in_place(T_map_scan.inverse(), out);
  return out;
}

struct Scene {
  std::vector<std::vector<Point3f>> scans;
  std::vector<Transform> poses;
  std::vector<std::span<const Point3f>> views() const {
    std::vector<std::span<const Point3f>> v;
    for (const auto& s : scans) v.emplace_back(s);
    return v;
  }
};

Scene corner_scene(double sigma, int per_plane = 1500) {
  Scene s;
  for (unsigned i = 0; i < 3; ++i) {
    const Transform T = make_transform(rotation_from_rpy(0.0, 0.0, 0.3 * i), {0.5 * i - 1.0, 0.2 * i, 0.4});
    s.poses.push_back(T);
    s.scans.push_back(to_scan_frame(corner_points(100 + i, per_plane, sigma), T));
  }
  return s;
}

TEST(MapQuality, AlignedPlanesScoreBetterThanAScanDisplacedBy5cm) {
  const Scene scene = corner_scene(0.005, 800);  // small: this test also runs under ASan
  MapQualityParams p;
  p.sample_step = 2;
  const auto views = scene.views();
  const MapQualityResult aligned = map_quality(views, scene.poses, p);

  std::vector<Transform> displaced = scene.poses;
  // Scan 1 placed 5 cm off along each axis, so each of the three planes is 5 cm off.
  displaced[1].pretranslate(Eigen::Vector3d(0.05, 0.05, 0.05));
  const MapQualityResult bad = map_quality(views, displaced, p);

  EXPECT_EQ(aligned.map_points, 3u * 2400u);
  EXPECT_EQ(aligned.queries, aligned.map_points / 2);
  EXPECT_GT(aligned.entropy_points, aligned.queries * 9 / 10);
  EXPECT_LT(aligned.mean_map_entropy, bad.mean_map_entropy - 0.1);
  EXPECT_LT(aligned.plane_residual_median, 0.006);
  EXPECT_GT(bad.plane_residual_mean_of_medians, aligned.plane_residual_mean_of_medians + 0.005);
  // The displaced scan is the worst one.
  ASSERT_EQ(bad.scan_plane_median.size(), 3u);
  EXPECT_GT(bad.scan_plane_median[1], 0.03);
  EXPECT_GT(bad.scan_plane_median[1], bad.scan_plane_median[0]);
  EXPECT_GT(bad.scan_plane_median[1], bad.scan_plane_median[2]);
}

TEST(MapQuality, PlaneResidualEqualsTheKnownOffset) {
  // Two noise-free scans of the floor only, the second 5 cm too high: every
  // residual of either scan against the other is 5 cm.
  std::mt19937 rng(7);
  std::uniform_real_distribution<float> u(-2.0f, 2.0f);
  std::vector<Point3f> a, b;
  for (int i = 0; i < 2000; ++i) a.emplace_back(u(rng), u(rng), 0.0f);
  for (int i = 0; i < 2000; ++i) b.emplace_back(u(rng), u(rng), 0.0f);
  const std::vector<std::span<const Point3f>> views = {a, b};
  const std::vector<Transform> poses = {Transform::Identity(),
                                        make_transform(Eigen::Matrix3d::Identity(), {0.0, 0.0, 0.05})};
  MapQualityParams p;
  p.entropy = false;
  const auto r = map_quality(views, poses, p);
  EXPECT_NEAR(r.scan_plane_median[0], 0.05, 1e-5);
  EXPECT_NEAR(r.scan_plane_median[1], 0.05, 1e-5);
  EXPECT_NEAR(r.plane_residual_median, 0.05, 1e-5);
  EXPECT_TRUE(std::isnan(r.mean_map_entropy));
  // Aligned, the residual vanishes.
  const std::vector<Transform> identity(2, Transform::Identity());
  EXPECT_LT(map_quality(views, identity, p).plane_residual_median, 1e-6);
}

TEST(MapQuality, EntropyOfAGaussianBlobMatchesTheFormula) {
  // All points in one neighbourhood: h = 0.5 ln((2πe)^3 σ^6) for N(0, σ² I).
  const double sigma = 0.1;
  std::mt19937 rng(8);
  std::normal_distribution<double> n(0.0, sigma);
  std::vector<Point3f> blob;
  for (int i = 0; i < 3000; ++i)
    blob.emplace_back(static_cast<float>(n(rng)), static_cast<float>(n(rng)), static_cast<float>(n(rng)));
  const std::vector<std::span<const Point3f>> views = {blob};
  const std::vector<Transform> poses = {make_transform(rotation_from_rpy(0.4, 0.2, 1.0), {30.0, -20.0, 5.0})};
  MapQualityParams p;
  p.radius = 50.0;
  p.plane_residual = false;
  p.sample_step = 10;
  const auto r = map_quality(views, poses, p);
  const double expected = 0.5 * (3.0 * std::log(2.0 * std::numbers::pi * std::numbers::e) + 6.0 * std::log(sigma));
  EXPECT_EQ(r.queries, 300u);
  EXPECT_EQ(r.entropy_points, 300u);
  EXPECT_NEAR(r.mean_map_entropy, expected, 0.05);
  // A single scan has no other scan to be compared with.
  EXPECT_TRUE(std::isnan(r.plane_residual_median));
}

TEST(MapQuality, SingularNeighbourhoodsAreSkippedUnlessANoiseFloorIsSet) {
  // Exact planes (no noise): a floor neighbourhood has a rank-2 covariance.
  std::vector<std::vector<Point3f>> floor_only(1);
  for (const Point3f& p : corner_points(9, 500, 0.0))
    if (p.z() == 0.0f) floor_only[0].push_back(p);
  const std::vector<std::span<const Point3f>> views = {floor_only[0]};
  const std::vector<Transform> poses = {Transform::Identity()};
  MapQualityParams p;
  p.radius = 1.0;
  const auto singular = map_quality(views, poses, p);
  EXPECT_EQ(singular.entropy_points, 0u);
  EXPECT_EQ(singular.entropy_skipped, singular.queries);
  p.noise_floor = 0.001;
  const auto floored = map_quality(views, poses, p);
  EXPECT_EQ(floored.entropy_points, floored.queries);
  EXPECT_TRUE(std::isfinite(floored.mean_map_entropy));
}

TEST(MapQuality, ResultDoesNotDependOnThreads) {
  const Scene scene = corner_scene(0.01, 800);
  const auto views = scene.views();
  MapQualityParams p;
  p.sample_step = 3;
  const auto one = map_quality(views, scene.poses, p);
  p.threads = 2;
  const auto two = map_quality(views, scene.poses, p);
  EXPECT_EQ(one.mean_map_entropy, two.mean_map_entropy);
  EXPECT_EQ(one.plane_residual_median, two.plane_residual_median);
  EXPECT_EQ(one.scan_plane_median, two.scan_plane_median);
  EXPECT_EQ(one.queries, 2400u);
}

TEST(MapQuality, RefusesBadInput) {
  const Scene scene = corner_scene(0.01, 100);
  const auto views = scene.views();
  MapQualityParams p;
  p.radius = 0.0;
  EXPECT_THROW(map_quality(views, scene.poses, p), InvalidArgument);
  p = {};
  p.min_neighbors = 2;
  EXPECT_THROW(p.validate(), InvalidArgument);
  p = {};
  p.threads = 0;
  EXPECT_THROW(p.validate(), InvalidArgument);
  p = {};
  const std::vector<Transform> too_few(2, Transform::Identity());
  EXPECT_THROW(map_quality(views, too_few, p), InvalidArgument);
  const std::vector<std::span<const Point3f>> empty(1);
  EXPECT_THROW(map_quality(empty, std::vector<Transform>(1, Transform::Identity()), p), InvalidArgument);
  std::vector<Point3f> with_nan = {Point3f(0, 0, 0), Point3f(std::nanf(""), 0, 0)};
  const std::vector<std::span<const Point3f>> nan_views = {with_nan};
  EXPECT_THROW(map_quality(nan_views, std::vector<Transform>(1, Transform::Identity()), p), InvalidArgument);
}

TEST(MapQuality, PointCloudOverloadAgrees) {
  const Scene scene = corner_scene(0.01, 500);
  std::vector<PointCloud> clouds(scene.scans.size());
  for (std::size_t i = 0; i < clouds.size(); ++i) clouds[i].points = scene.scans[i];
  MapQualityParams p;
  p.sample_step = 5;
  const auto a = map_quality(std::span<const PointCloud>(clouds), scene.poses, p);
  const auto b = map_quality(scene.views(), scene.poses, p);
  EXPECT_EQ(a.mean_map_entropy, b.mean_map_entropy);
  EXPECT_EQ(a.plane_residual_median, b.plane_residual_median);
}

}  // namespace
}  // namespace rescuemap
