#include <cmath>
#include <random>
#include <vector>

#include <gtest/gtest.h>

#include "rescuemap/core/error.hpp"
#include "rescuemap/core/rotation.hpp"
#include "rescuemap/eval/revisits.hpp"

namespace rescuemap {
namespace {

// A street canyon seen from the origin: ground z = -1 and walls y = ±4, 1..20 m
// ahead (x), in the scan frame; every scan of the scene is the same points.
PointCloud canyon(unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> x(-10.0, 10.0), y(-4.0, 4.0), h(-1.0, 3.0);
  PointCloud c;
  for (int k = 0; k < 20000; ++k) {
    c.points.emplace_back(static_cast<float>(x(rng)), static_cast<float>(y(rng)), -1.0f);
    c.points.emplace_back(static_cast<float>(x(rng)), 4.0f, static_cast<float>(h(rng)));
    c.points.emplace_back(static_cast<float>(x(rng)), -4.0f, static_cast<float>(h(rng)));
  }
  return c;
}

Transform at(double x, double y, double yaw_deg) {
  return make_transform(rotation_from_rotation_vector(Eigen::Vector3d(0, 0, yaw_deg * M_PI / 180.0)),
                        Eigen::Vector3d(x, y, 0));
}

// The scene in a scan taken at T_map_scan: the map-frame canyon moved into that frame.
PointCloud seen_from(const PointCloud& world, const Transform& T_map_scan) {
  PointCloud c = world;
  transform_in_place(T_map_scan.inverse(), c.points);
  return c;
}

TEST(Revisits, ConsistentPairIsTightAndShiftedPairIsBroken) {
  const PointCloud world = canyon(1);
  const Transform A = at(0, 0, 0), B = at(3, 0.5, 20);
  std::vector<PointCloud> clouds = {seen_from(world, A), seen_from(canyon(2), B)};
  std::vector<std::pair<int, int>> pairs = {{0, 1}};
  RevisitParams p;
  // True poses: the two scans of one scene agree to the sampling density (a few cm).
  std::vector<Transform> poses = {A, B};
  ConsistencyResult r = pair_consistency(clouds, poses, pairs, p);
  ASSERT_EQ(r.pairs.size(), 1u);
  EXPECT_LT(r.pairs[0].median, 0.1);
  EXPECT_GT(r.pairs[0].share, 0.9);
  EXPECT_FALSE(r.pairs[0].broken);
  EXPECT_EQ(r.broken, 0);
  // The second scan placed 0.6 m off across the canyon (the map doubles): broken.
  poses[1] = at(3, 1.1, 20);
  r = pair_consistency(clouds, poses, pairs, p);
  EXPECT_GT(r.pairs[0].median, 0.3);
  EXPECT_TRUE(r.pairs[0].broken);
  EXPECT_EQ(r.broken, 1);
  EXPECT_NEAR(r.mean_median, r.pairs[0].median, 1e-12);
  // The same figures with two threads.
  p.threads = 2;
  const ConsistencyResult r2 = pair_consistency(clouds, poses, pairs, p);
  EXPECT_EQ(r2.pairs[0].median, r.pairs[0].median);
  EXPECT_EQ(r2.pairs[0].share, r.pairs[0].share);
}

TEST(Revisits, RangeFilterAndSampling) {
  PointCloud a, b;
  for (int k = 0; k < 100; ++k) {
    a.points.emplace_back(1.0f + 0.1f * static_cast<float>(k), 0.0f, 0.0f);   // 1 .. 10.9 m
    b.points.emplace_back(1.0f + 0.1f * static_cast<float>(k), 0.05f, 0.0f);  // 5 cm beside
  }
  RevisitParams p;
  p.min_range = 1.95;
  p.max_range = 5.05;
  p.sample_step = 1;
  std::vector<PointCloud> clouds = {a, b};
  std::vector<Transform> poses = {Transform::Identity(), Transform::Identity()};
  std::vector<std::pair<int, int>> pairs = {{0, 1}};
  ConsistencyResult r = pair_consistency(clouds, poses, pairs, p);
  EXPECT_EQ(r.pairs[0].queries, 31u);  // the points at 2.0, 2.1, ..., 5.0 m
  EXPECT_NEAR(r.pairs[0].median, 0.05, 1e-5);
  EXPECT_DOUBLE_EQ(r.pairs[0].share, 1.0);
  p.sample_step = 4;
  r = pair_consistency(clouds, poses, pairs, p);
  EXPECT_EQ(r.pairs[0].queries, 8u);
}

TEST(Revisits, RefusesBadInput) {
  std::vector<PointCloud> clouds(2);
  std::vector<Transform> poses(1, Transform::Identity());
  std::vector<std::pair<int, int>> pairs = {{0, 1}};
  EXPECT_THROW(pair_consistency(clouds, poses, pairs, RevisitParams{}), InvalidArgument);
  poses.push_back(Transform::Identity());
  pairs = {{0, 2}};
  EXPECT_THROW(pair_consistency(clouds, poses, pairs, RevisitParams{}), InvalidArgument);
  RevisitParams bad;
  bad.good_dist = 3.0;  // > max_dist
  pairs = {{0, 1}};
  EXPECT_THROW(pair_consistency(clouds, poses, pairs, bad), InvalidArgument);
}

TEST(Revisits, PairsFromTrajectoryTakeTheNearestEarlierScan) {
  // Out along x and back: scan k at x = k for k <= 10, then x = 20 - k.
  std::vector<Transform> poses;
  for (int k = 0; k <= 20; ++k) poses.push_back(at(k <= 10 ? k : 20 - k, 0.0, 0.0));
  const auto pairs = revisit_pairs_from_trajectory(poses, 6, 0.5);
  // j = 13 (x = 7) is within 0.5 m of i = 7 (gap 6); j = 12 (x = 8) would need i = 8 (gap 4 < 6).
  ASSERT_FALSE(pairs.empty());
  EXPECT_EQ(pairs.front(), std::make_pair(7, 13));
  for (const auto& [i, j] : pairs) {
    EXPECT_GE(j - i, 6);
    EXPECT_EQ(i, 20 - j);
  }
  EXPECT_EQ(pairs.back(), std::make_pair(0, 20));
}

TEST(Revisits, SegmentDriftMeasuresTheRelativeError) {
  std::vector<Transform> ref, est;
  for (int k = 0; k <= 10; ++k) {
    ref.push_back(at(k, 0.0, 0.0));
    est.push_back(at(1.01 * k, 0.0, 0.0));  // 1 % scale drift
  }
  const auto d = segment_drift(est, ref, 5);
  ASSERT_EQ(d.size(), 2u);
  EXPECT_NEAR(d[0].path_m, 5.0, 1e-12);
  EXPECT_NEAR(d[0].translation_m, 0.05, 1e-9);
  EXPECT_NEAR(d[0].percent, 1.0, 1e-7);
  EXPECT_NEAR(d[1].rotation_deg, 0.0, 1e-9);
  EXPECT_THROW(segment_drift(est, std::vector<Transform>(3), 5), InvalidArgument);
}

}  // namespace
}  // namespace rescuemap
