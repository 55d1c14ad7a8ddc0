// The kd-tree's split rules (sliding midpoint for large nodes, leaf-rounded
// median below; issue 13) and its vector leaf scan: exact against brute force
// for every rule and several leaf sizes, on sets that stress the midpoint rule
// (scan rings with empty space between them, geometric clusters that a midpoint
// cut peels one by one, coordinates near the float range), and ties resolved
// the same way by nearest(), the batch and any thread count.

#include <cmath>
#include <numbers>
#include <random>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "rescuemap/search/backends/brute_force.hpp"
#include "rescuemap/search/distance.hpp"
#include "rescuemap/search/kdtree.hpp"
#include "search_test_util.hpp"

namespace rescuemap::split_tests {
namespace {

using namespace rescuemap::testing;

constexpr float kInfDist = std::numeric_limits<float>::infinity();

// A 16-ring spinning scanner in a 20 m x 12 m room: points on rings with wide
// empty space between them, plus a return stack at the sensor.
std::vector<Point3f> ring_scan(unsigned seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<float> noise(0.0F, 0.01F);
  std::vector<Point3f> p;
  for (int ring = 0; ring < 16; ++ring) {
    const double elev = (-15.0 + 2.0 * ring) * std::numbers::pi / 180.0;
    for (int a = 0; a < 900; ++a) {
      const double az = 2.0 * std::numbers::pi * a / 900.0;
      const double dx = std::cos(elev) * std::cos(az), dy = std::cos(elev) * std::sin(az), dz = std::sin(elev);
      // Distance to the walls |x| = 10, |y| = 6, floor z = -1.2, ceiling z = 2.
      double t = 1e9;
      if (dx != 0) t = std::min(t, (dx > 0 ? 10.0 : -10.0) / dx);
      if (dy != 0) t = std::min(t, (dy > 0 ? 6.0 : -6.0) / dy);
      if (dz != 0) t = std::min(t, (dz > 0 ? 2.0 : -1.2) / dz);
      const auto r = static_cast<float>(t);
      p.push_back(Point3f(r * static_cast<float>(dx) + noise(rng), r * static_cast<float>(dy) + noise(rng),
                          r * static_cast<float>(dz) + noise(rng)));
    }
  }
  for (int i = 0; i < 200; ++i) p.push_back(Point3f::Zero());
  return p;
}

// Points at 2^-k along x (and a few copies offset in y): every midpoint cut
// peels off the outermost point, the deepest tree a midpoint rule can build.
std::vector<Point3f> geometric_clusters() {
  std::vector<Point3f> p;
  for (int k = 0; k < 120; ++k) {
    const float x = std::ldexp(1.0F, -k);
    for (int j = 0; j < 5; ++j) p.push_back(Point3f(x, 0.001F * static_cast<float>(j), 0.0F));
  }
  return p;
}

// A room-sized cloud plus two points near the float range on x: the root's
// midpoint cut computed as lo + (hi - lo) / 2 would overflow to infinity, put
// every point on one side and never terminate.
std::vector<Point3f> huge_coordinates() {
  std::vector<Point3f> p = uniform_points(2000, 21, 10.0F);
  p.push_back(Point3f(-3.4e38F, 0.0F, 0.0F));
  p.push_back(Point3f(3.4e38F, 1.0F, 0.0F));
  return p;
}

std::vector<Point3f> queries_around(const std::vector<Point3f>& pts, unsigned seed, float jitter) {
  std::mt19937 rng(seed);
  std::normal_distribution<float> g(0.0F, jitter);
  std::vector<Point3f> q;
  for (std::size_t i = 0; i < pts.size(); i += 7) q.push_back(pts[i]);                                    // twins
  for (std::size_t i = 3; i < pts.size(); i += 5) q.push_back(pts[i] + Point3f(g(rng), g(rng), g(rng)));  // near
  q.push_back(Point3f(0.0F, 0.0F, 0.0F));
  return q;
}

struct Case {
  int leaf_size;
  int median_below_leaves;
};

class KdTreeSplits : public ::testing::TestWithParam<Case> {};

TEST_P(KdTreeSplits, NearestKnnRadiusMatchBruteForce) {
  const Case c = GetParam();
  const std::string what = "leaf " + std::to_string(c.leaf_size) + " median_below " +
                           std::to_string(c.median_below_leaves);
  struct Set {
    std::string name;
    std::vector<Point3f> pts;
    float jitter;
    std::vector<float> dists;
  };
  const std::vector<Set> sets = {
      {"rings", ring_scan(3), 0.1F, {0.0F, 0.05F, 0.1F, 0.5F, kInfDist}},
      {"geometric", geometric_clusters(), 1e-4F, {0.0F, 1e-6F, 1e-3F, 0.1F, kInfDist}},
      {"huge", huge_coordinates(), 0.5F, {0.0F, 0.1F, 1.0F, kInfDist}},
  };
  KdTreeParams kp;
  kp.leaf_size = c.leaf_size;
  kp.median_below_leaves = c.median_below_leaves;
  for (const Set& set : sets) {
    KdTree tree(kp);
    tree.build(set.pts);
    ASSERT_EQ(tree.size(), set.pts.size());
    for (std::uint32_t i = 0; i < set.pts.size(); i += 13) ASSERT_EQ(tree.point(i), set.pts[i]) << set.name;
    BruteForceIndex brute;
    brute.build(set.pts);
    const std::vector<Point3f> queries = queries_around(set.pts, 7, set.jitter);
    for (const float md : set.dists) expect_nearest_matches(tree, brute, queries, md, what + " " + set.name);
    std::vector<Point3f> few;
    for (std::size_t i = 0; i < queries.size(); i += 9) few.push_back(queries[i]);
    expect_knn_matches(tree, brute, few, 5, set.dists[2], what + " " + set.name);
    expect_radius_matches(tree, brute, few, set.dists[2], 0, what + " " + set.name);
  }
}

INSTANTIATE_TEST_SUITE_P(Rules, KdTreeSplits,
                         ::testing::Values(Case{32, 4}, Case{32, 0}, Case{32, 1 << 24}, Case{1, 4}, Case{7, 0},
                                           Case{16, 2}, Case{64, 4}, Case{256, 4}));

// Ties in the vector leaf scan: points on a sphere around the query, several per
// chunk and across chunks of one leaf and across leaves, all at the same float
// distance. Every path must return one of them at that distance, and the same
// one for nearest(), the batch and 1 or 2 threads.
TEST(KdTreeTies, EquidistantPointsGiveOneAnswerOnEveryPath) {
  std::vector<Point3f> pts;
  const float r = 0.25F;
  for (int rep = 0; rep < 40; ++rep) {
    pts.push_back(Point3f(r, 0, 0));
    pts.push_back(Point3f(-r, 0, 0));
    pts.push_back(Point3f(0, r, 0));
    pts.push_back(Point3f(0, -r, 0));
    pts.push_back(Point3f(0, 0, r));
    pts.push_back(Point3f(0, 0, -r));
    pts.push_back(Point3f(0.5F + 0.01F * static_cast<float>(rep), 0.5F, 0.5F));  // farther, distinct
  }
  const std::vector<Point3f> queries(600, Point3f::Zero());
  for (const int leaf : {32, 8, 64}) {
    KdTreeParams kp;
    kp.leaf_size = leaf;
    KdTree tree(kp);
    tree.build(pts);
    const Neighbor single = tree.nearest(Point3f::Zero(), 1.0F);
    ASSERT_TRUE(single.found());
    EXPECT_EQ(single.sq_dist, r * r);
    EXPECT_EQ(squared_distance(pts[single.index], Point3f::Zero()), r * r);
    std::vector<Neighbor> b1(queries.size()), b2(queries.size());
    tree.nearest_batch(queries, 1.0F, b1, 1);
    tree.nearest_batch(queries, 1.0F, b2, 2);
    for (std::size_t i = 0; i < queries.size(); ++i) {
      ASSERT_TRUE(b1[i].found());
      EXPECT_EQ(b1[i].sq_dist, r * r);
      EXPECT_EQ(b1[i].index, b2[i].index) << "query " << i;
    }
    // The first query of each block of the batch has no hint: it is nearest().
    EXPECT_EQ(b1[0].index, single.index);
  }
}

}  // namespace
}  // namespace rescuemap::split_tests
