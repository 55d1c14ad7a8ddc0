// The kd-tree on clouds with many identical points (invalid returns at
// (0, 0, 0)): exact against brute force with 0 %, 10 % and 50 % duplicates,
// with bounded leaves.

#include <algorithm>
#include <random>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "rescuemap/search/backends/brute_force.hpp"
#include "rescuemap/search/kdtree.hpp"
#include "search_test_util.hpp"

namespace rescuemap::duplicate_tests {
namespace {

using namespace rescuemap::testing;

// n points: a share `dup` of them at (0, 0, 0), interleaved as a scanner
// writes them, plus a smaller stack at (0.5, 0.5, 0.5); the rest uniform.
std::vector<Point3f> cloud_with_duplicates(std::size_t n, double dup, unsigned seed) {
  std::vector<Point3f> pts = uniform_points(n, seed, 2.0F);
  std::mt19937 rng(seed + 100);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  for (auto& p : pts) {
    const double r = u(rng);
    if (r < dup) p = Point3f::Zero();
    else if (r < dup * 1.1) p = Point3f(0.5F, 0.5F, 0.5F);
  }
  return pts;
}

std::vector<Point3f> queries_near_duplicates(unsigned seed) {
  std::vector<Point3f> q = uniform_points(300, seed, 2.0F);
  const std::vector<Point3f> near = uniform_points(200, seed + 1, 0.05F);
  q.insert(q.end(), near.begin(), near.end());
  q.push_back(Point3f::Zero());
  q.push_back(Point3f(0.5F, 0.5F, 0.5F));
  return q;
}

std::vector<std::uint32_t> sorted_indices(const std::vector<Neighbor>& v) {
  std::vector<std::uint32_t> out;
  for (const Neighbor& n : v) out.push_back(n.index);
  std::sort(out.begin(), out.end());
  return out;
}

class KdTreeDuplicates : public ::testing::TestWithParam<double> {};

TEST_P(KdTreeDuplicates, MatchesBruteForceWithBoundedLeaves) {
  const double dup = GetParam();
  const std::string what = "dup " + std::to_string(dup);
  const std::vector<Point3f> pts = cloud_with_duplicates(20000, dup, 5);
  KdTree tree;
  tree.build(pts);
  BruteForceIndex brute;
  brute.build(pts);
  const KdTreeStats st = tree.stats();
  EXPECT_LE(st.max_leaf_points, static_cast<std::size_t>(tree.params().leaf_size)) << what;
  if (dup > 0.0) {
    EXPECT_GT(st.collapsed, static_cast<std::size_t>(dup * 0.9 * 20000)) << what;
  }
  const std::vector<Point3f> q = queries_near_duplicates(9);
  for (float md : {0.01F, 0.1F, std::numeric_limits<float>::infinity()}) expect_nearest_matches(tree, brute, q, md, what);
  // Every returned index holds a point at the reported distance (ties may pick any duplicate).
  for (const Point3f& x : q) {
    const Neighbor a = tree.nearest(x, 1.0F);
    if (a.found()) {
      EXPECT_FLOAT_EQ((pts[a.index] - x).squaredNorm(), a.sq_dist) << what;
    }
  }
  const std::vector<Point3f> few(q.end() - 60, q.end());
  expect_knn_matches(tree, brute, few, 10, 1.0F, what);
  expect_knn_matches(tree, brute, few, 3000, 0.2F, what);
  // Radius: exactly the same set of indices (every duplicate inside is reported once).
  std::vector<Neighbor> a, b;
  for (const Point3f& x : few) {
    tree.radius(x, 0.08F, 0, a);
    brute.radius(x, 0.08F, 0, b);
    ASSERT_EQ(sorted_indices(a), sorted_indices(b)) << what;
  }
  expect_radius_matches(tree, brute, few, 0.08F, 25, what);
  // Points keep their coordinates through point(i), duplicates included.
  for (std::uint32_t i = 0; i < pts.size(); i += 37) ASSERT_EQ(tree.point(i), pts[i]) << what;
}

INSTANTIATE_TEST_SUITE_P(Shares, KdTreeDuplicates, ::testing::Values(0.0, 0.1, 0.5));

TEST(KdTreeDuplicatesOnly, ACloudOfOneRepeatedPoint) {
  const std::vector<Point3f> pts(5000, Point3f(1.0F, -2.0F, 0.5F));
  KdTree tree;
  tree.build(pts);
  EXPECT_EQ(tree.stats().leaves, 1u);
  EXPECT_EQ(tree.stats().max_leaf_points, 1u);
  const Neighbor n = tree.nearest(Point3f(1.0F, -2.0F, 0.6F), 1.0F);
  ASSERT_TRUE(n.found());
  EXPECT_NEAR(n.sq_dist, 0.01F, 1e-6F);
  std::vector<Neighbor> out;
  tree.radius(Point3f(1.0F, -2.0F, 0.5F), 0.001F, 0, out);
  EXPECT_EQ(out.size(), pts.size());
  EXPECT_EQ(sorted_indices(out).back(), 4999u);
  tree.knn(Point3f(1.0F, -2.0F, 0.5F), 7, 1.0F, out);
  EXPECT_EQ(out.size(), 7u);
}

}  // namespace
}  // namespace rescuemap::duplicate_tests
