// The data-adaptive rules of the mapper (adaptive.hpp): KISS-ICP's model
// deviation and threshold on synthetic sequences with known deviations, the
// range quantile, and the mapper using both (the sizes it reports).

#include <cmath>
#include <random>
#include <vector>

#include <gtest/gtest.h>

#include "rescuemap/core/error.hpp"
#include "rescuemap/core/rotation.hpp"
#include "rescuemap/mapping/adaptive.hpp"
#include "rescuemap/mapping/mapper.hpp"
#include "rescuemap/mapping/voxel_reduce.hpp"

namespace rescuemap {
namespace {

Transform adaptive_yaw_shift(double yaw_deg, double tx) {
  return make_transform(rotation_from_rotation_vector(Eigen::Vector3d(0, 0, yaw_deg * M_PI / 180.0)),
                        Eigen::Vector3d(tx, 0, 0));
}

TEST(Adaptive, ModelDeviationIsChordAtRangePlusTranslation) {
  // 2 r sin(θ/2) + ‖t‖: 1° at 30 m is a 0.5236 m chord; plus 0.2 m.
  EXPECT_NEAR(model_deviation_m(adaptive_yaw_shift(1.0, 0.2), 30.0), 2 * 30.0 * std::sin(0.5 * M_PI / 180.0) + 0.2, 1e-12);
  EXPECT_NEAR(model_deviation_m(Transform::Identity(), 30.0), 0.0, 1e-15);
  EXPECT_NEAR(model_deviation_m(adaptive_yaw_shift(0.0, 0.3), 100.0), 0.3, 1e-12);
}

TEST(Adaptive, ThresholdIsThreeSigmaOfTheKnownDeviations) {
  AdaptiveParams p;
  p.initial_max_dist = 2.0;
  p.min_max_dist = 0.05;
  AdaptiveThreshold t(p, 0.0);
  EXPECT_EQ(t.samples(), 0);
  EXPECT_DOUBLE_EQ(t.max_dist(), 2.0);  // the initial value before any sample
  // Pure translations 0.1, 0.2, ..., 0.5 m: mean of squares = 0.11, σ = 0.3317 m.
  for (int k = 1; k <= 5; ++k) t.add(adaptive_yaw_shift(0.0, 0.1 * k), 20.0);
  EXPECT_EQ(t.samples(), 5);
  EXPECT_NEAR(t.sigma(), std::sqrt(0.11), 1e-12);
  EXPECT_NEAR(t.max_dist(), 3.0 * std::sqrt(0.11), 1e-12);
  // A rotation of 0.5° at 20 m adds its chord: δ = 2·20·sin(0.25°) = 0.17453 m.
  t.add(adaptive_yaw_shift(0.5, 0.0), 20.0);
  const double chord = 40.0 * std::sin(0.25 * M_PI / 180.0);
  EXPECT_NEAR(t.sigma(), std::sqrt((0.55 + chord * chord) / 6.0), 1e-12);
}

TEST(Adaptive, ThresholdKeepsItsBoundsAndSkipsSmallMotions) {
  AdaptiveParams p;
  p.min_max_dist = 0.0;
  p.min_voxels = 3.0;
  p.max_max_dist = 1.5;
  p.min_motion = 0.05;
  AdaptiveThreshold t(p, 0.1);  // lower bound 3 voxels = 0.3 m
  EXPECT_DOUBLE_EQ(t.lower_bound(), 0.3);
  t.add(adaptive_yaw_shift(0.0, 0.01), 10.0);  // below min_motion: not counted
  EXPECT_EQ(t.samples(), 0);
  t.add(adaptive_yaw_shift(0.0, 0.06), 10.0);  // 3σ = 0.18 m < the lower bound
  EXPECT_EQ(t.samples(), 1);
  EXPECT_DOUBLE_EQ(t.max_dist(), 0.3);
  t.add(adaptive_yaw_shift(0.0, 5.0), 10.0);  // a wild deviation: capped at max_max_dist
  EXPECT_DOUBLE_EQ(t.max_dist(), 1.5);
}

TEST(Adaptive, RangeQuantileOfKnownRanges) {
  std::vector<Point3f> pts;
  for (int k = 1; k <= 101; ++k) pts.emplace_back(0.0f, static_cast<float>(k), 0.0f);  // ranges 1..101 m
  pts.emplace_back(std::nanf(""), 0.0f, 0.0f);                                      // ignored
  EXPECT_DOUBLE_EQ(range_quantile(pts, 0.5), 51.0);
  EXPECT_DOUBLE_EQ(range_quantile(pts, 0.95), 96.0);
  EXPECT_DOUBLE_EQ(range_quantile(pts, 1.0), 101.0);
  EXPECT_DOUBLE_EQ(range_quantile({}, 0.95), 0.0);
}

// A 100 x 100 grid with 1 cm spacing: 2500 voxels are 2 x 2 blocks, so the size is
// just over 2 cm (the smallest size at which the count falls to the target or below).
TEST(Adaptive, VoxelSizeForPointsHitsTheTargetCount) {
  PointCloud grid;
  for (int x = 0; x < 100; ++x)
    for (int y = 0; y < 100; ++y) grid.points.emplace_back(0.01f * x + 0.005f, 0.01f * y + 0.005f, 0.0f);
  const double v = voxel_size_for_points(grid, 2500);
  EXPECT_GT(v, 0.0199);
  EXPECT_LT(v, 0.0215);
  VoxelParams vp;
  vp.size = v;
  EXPECT_LE(voxel_reduce(grid, vp).size(), 2500u);
  vp.size = v / 1.02;  // the bisection's resolution: a little finer keeps more than the target
  EXPECT_GT(voxel_reduce(grid, vp).size(), 2500u);
  EXPECT_DOUBLE_EQ(voxel_size_for_points(grid, 10000), 0.0);  // not more points than the target: no reduction
}

TEST(Adaptive, BadParametersAreRefusedWithTheirName) {
  AdaptiveParams p;
  p.sigma_factor = 0.0;
  try {
    p.validate();
    FAIL() << "expected InvalidArgument";
  } catch (const InvalidArgument& e) {
    EXPECT_NE(std::string(e.what()).find("adaptive.sigma_factor"), std::string::npos) << e.what();
  }
  AdaptiveParams q;
  q.min_max_dist = 2.0;
  q.max_max_dist = 1.0;
  EXPECT_THROW(q.validate(), InvalidArgument);
  MapperParams m;
  m.icp.max_dist = -1.0;
  EXPECT_THROW(m.validate(), InvalidArgument);
}

// A box room 10 x 8 x 3 m sampled on its walls, seen from near its centre.
std::vector<Point3f> adaptive_room(unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> u(0.0f, 1.0f);
  std::vector<Point3f> s;
  auto plane = [&](Point3f o, Point3f a, Point3f b, int n) {
    for (int i = 0; i < n; ++i) s.push_back(o + a * u(rng) + b * u(rng));
  };
  const Point3f X(1, 0, 0), Y(0, 1, 0), Z(0, 0, 1), o(-5, -4, -1);
  plane(o, 10 * X, 8 * Y, 6000);
  plane(o + 3 * Z, 10 * X, 8 * Y, 3000);
  plane(o, 10 * X, 3 * Z, 2000);
  plane(o + 8 * Y, 10 * X, 3 * Z, 2000);
  plane(o, 8 * Y, 3 * Z, 2000);
  plane(o + 10 * X, 8 * Y, 3 * Z, 2000);
  plane(Point3f(1, 1, -1), 0.5f * X, 3 * Z, 600);  // a pillar breaks the symmetry
  plane(Point3f(1, 1, -1), 0.5f * Y, 3 * Z, 600);
  return s;
}

// The mapper derives the distance from the odometry's error: a known odometry error
// per step gives the distance it predicts (the voxel rule: the test above and the
// hannover1 data test).
TEST(Adaptive, MapperDerivesTheDistanceFromTheOdometryError) {
  const std::vector<Point3f> scene = adaptive_room(3);
  MapperParams p;  // the defaults: icp.max_dist = 0, voxel.size = 0, adaptive.voxel
  p.loop.enabled = false;
  // The room's 18k points stay unreduced (fewer than the target), so the registration is
  // exact on this noise-free scene and the deviations are the odometry's alone.
  p.adaptive.voxel_points = 50000;
  Mapper m(p);
  std::vector<double> expected_dev;
  for (int i = 0; i < 6; ++i) {
    const Transform T_world_scan = adaptive_yaw_shift(2.0 * i, 0.3 * i);
    // Odometry error: 10 cm along y per step, accumulating (the registration removes it).
    const Transform T_odom = make_transform(Eigen::Matrix3d::Identity(), Eigen::Vector3d(0, 0.1 * i, 0)) * T_world_scan;
    ScanInput in;
    in.cloud.points = scene;
    transform_in_place(T_world_scan.inverse(), in.cloud.points);
    in.T_odom_scan = T_odom;
    const ScanReport& r = m.add_scan(std::move(in));
    ASSERT_TRUE(r.accepted) << i << ": " << r.reason;
    EXPECT_EQ(r.voxel_size, 0.0);
    EXPECT_EQ(r.reduced_points, r.points);
    if (i == 1) {
      EXPECT_DOUBLE_EQ(r.max_dist, p.adaptive.initial_max_dist);
    }
    if (i >= 2) {
      // Every step's model deviation is the 10 cm odometry error (the registration finds the
      // truth to well under a millimetre), so the distance is 3 x 10 cm, or the voxel floor.
      const double floor = p.adaptive.min_voxels * r.voxel_size;
      EXPECT_NEAR(r.max_dist, std::max(3.0 * 0.1, floor), 3e-3) << i;
    }
  }
  for (int i = 0; i < 6; ++i) {
    const Transform d = adaptive_yaw_shift(2.0 * i, 0.3 * i).inverse() * m.pose(i);
    EXPECT_LT(translation_norm(d), 0.01) << i;
  }
}

// A first scan with no more points than voxel_points is not reduced (voxel 0); the
// distance floor then comes from its point spacing. Without it, a robot that stands still
// for the first two scans (an exact registration: deviation 0, σ = 0) left the distance at
// 1e-6 m and every later scan was refused (hannover1 with voxel_points 16000: 213 of 215).
TEST(Adaptive, UnreducedScansKeepAFloorFromTheirPointSpacing) {
  const std::vector<Point3f> scene = adaptive_room(5);
  const double spacing = median_point_spacing(scene);
  ASSERT_GT(spacing, 0.0);
  MapperParams p;
  p.loop.enabled = false;
  p.adaptive.voxel_points = 50000;  // more than the room's points: no reduction
  Mapper m(p);
  for (int i = 0; i < 6; ++i) {
    const int stop = std::max(0, i - 1);  // scans 0 and 1 from the same pose
    const Transform T_world_scan = adaptive_yaw_shift(2.0 * stop, 0.3 * stop);
    ScanInput in;
    in.cloud.points = scene;
    transform_in_place(T_world_scan.inverse(), in.cloud.points);
    in.T_odom_scan = make_transform(Eigen::Matrix3d::Identity(), Eigen::Vector3d(0, 0.05 * stop, 0)) * T_world_scan;
    const ScanReport& r = m.add_scan(std::move(in));
    EXPECT_TRUE(r.accepted) << i << ": " << r.reason;
    EXPECT_EQ(r.voxel_size, 0.0);
    if (i >= 2) {
      EXPECT_GE(r.max_dist, p.adaptive.min_voxels * spacing - 1e-12) << i;
    }
  }
  for (int i = 2; i < 6; ++i) {
    const Transform d = adaptive_yaw_shift(2.0 * (i - 1), 0.3 * (i - 1)).inverse() * m.pose(i);
    EXPECT_LT(translation_norm(d), 0.01) << i;
  }
  // The spacing itself: a grid of 3 cm has its nearest other point at 3 cm.
  std::vector<Point3f> grid;
  for (int x = 0; x < 30; ++x)
    for (int y = 0; y < 30; ++y) grid.emplace_back(0.03f * static_cast<float>(x), 0.03f * static_cast<float>(y), 0.0f);
  EXPECT_NEAR(median_point_spacing(grid), 0.03, 1e-6);
  EXPECT_EQ(median_point_spacing(std::span(grid).subspan(0, 1)), 0.0);
}

}  // namespace
}  // namespace rescuemap
