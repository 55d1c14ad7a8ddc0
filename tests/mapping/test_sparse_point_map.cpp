// The sparse point map against a brute-force implementation of its definition
// (Holz & Behnke 2010): M_i = M_{i-1} ∪ {d ∈ D_i | no m ∈ M with ‖d − m‖ < d_min}, the scan's
// points taken in order, each one that joined counting for the later ones.

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>
#include <vector>

#include <gtest/gtest.h>

#include "rescuemap/core/error.hpp"
#include "rescuemap/mapping/sparse_point_map.hpp"

namespace rescuemap {
namespace {

// The definition, literally: every new point against the whole map so far,
// including the points of this scan that joined before it.
void brute_insert(std::vector<Point3f>& map, const std::vector<Point3f>& scan, float d_min) {
  const float d2 = d_min * d_min;
  for (const Point3f& d : scan) {
    bool near = false;
    for (std::size_t j = 0; j < map.size() && !near; ++j) near = (map[j] - d).squaredNorm() < d2;
    if (!near) map.push_back(d);
  }
}

std::vector<Point3f> random_scan(std::mt19937& rng, std::size_t n, float extent, Point3f offset) {
  std::uniform_real_distribution<float> u(0.0f, extent);
  std::vector<Point3f> pts(n);
  for (auto& p : pts) p = Point3f(u(rng), u(rng), u(rng)) + offset;
  return pts;
}

TEST(SparsePointMap, MatchesBruteForceOverManyScans) {
  std::mt19937 rng(42);
  const double d_min = 0.05;
  SparsePointMap map(d_min);
  std::vector<Point3f> ref;
  for (int scan = 0; scan < 12; ++scan) {
    // Overlapping boxes, dense enough that many points fall within d_min of the map,
    // and negative coordinates to exercise the cell arithmetic on both sides of 0.
    auto pts = random_scan(rng, 800, 0.6f, Point3f(-0.3f + 0.05f * scan, -0.2f, -0.4f));
    const auto r = map.insert(pts, scan % 2 == 0 ? 1 : 2);
    const std::size_t before = ref.size();
    brute_insert(ref, pts, static_cast<float>(d_min));
    EXPECT_EQ(r.offered, pts.size());
    EXPECT_EQ(r.added, ref.size() - before);
    EXPECT_EQ(r.first_index, before);
    ASSERT_EQ(map.size(), ref.size());
    for (std::size_t i = 0; i < ref.size(); ++i) ASSERT_EQ(map.points()[i], ref[i]) << "point " << i;
  }
  EXPECT_GT(ref.size(), 800u);
  EXPECT_LT(ref.size(), 12u * 800u);  // the density bound did remove points
}

TEST(SparsePointMap, PointsOfOneScanAreTestedAgainstTheEarlierOnes) {
  SparsePointMap map(0.1);
  // Two identical points in one scan: only the first joins.
  std::vector<Point3f> scan{Point3f(1, 1, 1), Point3f(1, 1, 1), Point3f(1.05f, 1, 1), Point3f(1.2f, 1, 1)};
  EXPECT_EQ(map.insert(scan).added, 2u);
  ASSERT_EQ(map.size(), 2u);
  EXPECT_EQ(map.points()[0], Point3f(1, 1, 1));
  EXPECT_EQ(map.points()[1], Point3f(1.2f, 1, 1));
  // The same points again: now the map holds them, so none joins.
  EXPECT_EQ(map.insert(scan).added, 0u);
  // A chain 0.06 apart: 0 joins, 0.06 conflicts with it, 0.12 joins (0.12 from 0 is >= d_min).
  SparsePointMap chain(0.1);
  std::vector<Point3f> c{Point3f(0, 0, 0), Point3f(0.06f, 0, 0), Point3f(0.12f, 0, 0)};
  EXPECT_EQ(chain.insert(c).added, 2u);
  EXPECT_EQ(chain.points()[1], Point3f(0.12f, 0, 0));
}

TEST(SparsePointMap, EveryPairOfMapPointsIsAtLeastDMinApart) {
  std::mt19937 rng(9);
  SparsePointMap map(0.05);
  for (int s = 0; s < 3; ++s) map.insert(random_scan(rng, 3000, 0.5f, Point3f(0.1f * s, 0, 0)), 2);
  const auto pts = map.points();
  for (std::size_t i = 0; i < pts.size(); ++i)
    for (std::size_t j = i + 1; j < pts.size(); ++j)
      ASSERT_GE((pts[i] - pts[j]).squaredNorm(), 0.05f * 0.05f) << i << " " << j;
}

TEST(SparsePointMap, StrictDistanceAtTheBoundary) {
  // ‖d − m‖ < d_min rejects; exactly d_min (representable: 0.5 in float) is kept.
  SparsePointMap map(0.5);
  std::vector<Point3f> a{Point3f(0, 0, 0)};
  map.insert(a);
  std::vector<Point3f> at{Point3f(0.5f, 0, 0)}, inside{Point3f(0.4999f, 0, 0)};
  EXPECT_FALSE(map.has_point_within_min_dist(at[0]));
  EXPECT_TRUE(map.has_point_within_min_dist(inside[0]));
  EXPECT_EQ(map.insert(inside).added, 0u);
  EXPECT_EQ(map.insert(at).added, 1u);
}

TEST(SparsePointMap, CellBoundariesAndFarCoordinates) {
  // Pairs straddling cell borders (cell edge 2·d_min = 0.2) in every axis, near the origin
  // and 5 km away, all within d_min of each other.
  SparsePointMap map(0.1);
  for (float base : {0.0f, 0.2f, -0.2f, 5000.0f}) {
    for (int axis = 0; axis < 3; ++axis) {
      Point3f m = Point3f::Constant(base + 1.0f);
      m[axis] = base + 0.19f;
      Point3f d = m;
      d[axis] = base + 0.21f;
      map.clear();
      std::vector<Point3f> one{m}, two{d};
      map.insert(one);
      EXPECT_TRUE(map.has_point_within_min_dist(d)) << "base " << base << " axis " << axis;
      EXPECT_EQ(map.insert(two).added, 0u);
    }
  }
}

// insert() can name the scan point behind each added map point (what MapStore uses
// to carry GICP covariances along): in order, and exactly the added ones.
TEST(SparsePointMap, InsertNamesTheScanPointOfEachAddedPoint) {
  std::mt19937 rng(23);
  std::uniform_real_distribution<float> u(-1.0f, 1.0f);
  SparsePointMap map(0.05);
  std::vector<std::uint32_t> joined;
  for (int s = 0; s < 4; ++s) {
    std::vector<Point3f> scan(5000);
    for (auto& p : scan) p = Point3f(u(rng), u(rng), 0.1f * u(rng));
    scan[7] = Point3f(NAN, 0, 0);
    const SparseInsertResult r = map.insert(scan, 2, &joined);
    ASSERT_EQ(joined.size(), r.added);
    for (std::size_t k = 0; k < r.added; ++k) {
      ASSERT_EQ(map.points()[r.first_index + k], scan[joined[k]]) << "scan " << s << " point " << k;
      if (k > 0) {
        ASSERT_LT(joined[k - 1], joined[k]);
      }
    }
    EXPECT_EQ(std::count(joined.begin(), joined.end(), 7u), 0);
  }
}

TEST(SparsePointMap, ThreadCountDoesNotChangeTheResult) {
  std::mt19937 rng(7);
  SparsePointMap a(0.02), b(0.02);
  for (int s = 0; s < 4; ++s) {
    auto pts = random_scan(rng, 20000, 1.0f, Point3f::Zero());
    a.insert(pts, 1);
    b.insert(pts, 2);
  }
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t i = 0; i < a.size(); ++i) ASSERT_EQ(a.points()[i], b.points()[i]);
}

TEST(SparsePointMap, NonFinitePointsNeverJoinAndBadParamsAreRefused) {
  SparsePointMap map(0.1);
  std::vector<Point3f> scan{Point3f(NAN, 0, 0), Point3f(0, INFINITY, 0), Point3f(0, 0, 0)};
  EXPECT_EQ(map.insert(scan).added, 1u);
  EXPECT_THROW(SparsePointMap(0.0), InvalidArgument);
  EXPECT_THROW(SparsePointMap(-1.0), InvalidArgument);
  EXPECT_THROW(map.insert(scan, 0), InvalidArgument);
  SparseMapParams p;
  p.min_dist = 20.0;
  EXPECT_THROW(p.validate(), InvalidArgument);
}

// has_point_within_min_dist against the definition, for random probes.
void expect_queries_match(const SparsePointMap& map, const std::vector<Point3f>& ref, std::mt19937& rng,
                          Point3f lo, float extent, int n) {
  std::uniform_real_distribution<float> u(0.0f, extent);
  const float d2 = static_cast<float>(map.min_dist()) * static_cast<float>(map.min_dist());
  for (int q = 0; q < n; ++q) {
    const Point3f p = lo + Point3f(u(rng), u(rng), u(rng));
    bool near = false;
    for (std::size_t j = 0; j < ref.size() && !near; ++j) near = (ref[j] - p).squaredNorm() < d2;
    ASSERT_EQ(map.has_point_within_min_dist(p), near) << "probe " << q;
  }
}

TEST(SparsePointMap, TableDoublesIncrementallyAndStaysExact) {
  // Enough cells for the table (1024 slots at the start) to double four times;
  // the incremental doubling is in progress during several of the inserts, so
  // lookups and new cells go through both tables. Negative coordinates throughout.
  std::mt19937 rng(3);
  const double d_min = 0.02;
  SparsePointMap map(d_min);
  std::vector<Point3f> ref;
  int inserts_while_migrating = 0;
  for (int scan = 0; scan < 24; ++scan) {
    if (map.table_migrating()) {
      ++inserts_while_migrating;
      expect_queries_match(map, ref, rng, Point3f(-1.1f, -0.35f, -0.3f), 2.5f, 300);
    }
    auto pts = random_scan(rng, 400, 0.5f, Point3f(-1.0f + 0.06f * scan, -0.3f, -0.25f));
    const auto r = map.insert(pts, 1 + scan % 2);
    const std::size_t before = ref.size();
    brute_insert(ref, pts, static_cast<float>(d_min));
    ASSERT_EQ(r.added, ref.size() - before) << "scan " << scan;
    ASSERT_EQ(map.size(), ref.size());
    for (std::size_t i = 0; i < ref.size(); ++i) ASSERT_EQ(map.points()[i], ref[i]) << "point " << i;
  }
  EXPECT_GE(map.table_capacity(), 16384u);
  EXPECT_GT(inserts_while_migrating, 0);
  EXPECT_LE(2 * map.cell_count(), map.table_capacity() + 2);
  expect_queries_match(map, ref, rng, Point3f(-1.1f, -0.35f, -0.3f), 2.5f, 2000);
}

TEST(SparsePointMap, AppendUncheckedGrowsAcrossDoublingsAndFindsEveryPoint) {
  // One big append (the table doubles many times inside it, including while a
  // doubling is still draining) and then every point must be found again.
  std::mt19937 rng(5);
  SparsePointMap map(0.01);
  std::vector<Point3f> pts = random_scan(rng, 60000, 4.0f, Point3f(-2.0f, -2.0f, -2.0f));
  map.append_unchecked(pts);
  ASSERT_EQ(map.size(), pts.size());
  for (std::size_t i = 0; i < pts.size(); ++i) {
    ASSERT_EQ(map.points()[i], pts[i]);
    ASSERT_TRUE(map.has_point_within_min_dist(pts[i] + Point3f(0.004f, -0.004f, 0.004f))) << i;
  }
  EXPECT_LE(2 * map.cell_count(), map.table_capacity() + 2);
}

TEST(SparsePointMap, ReplaceUncheckedIsClearThenAppendInTheSameMemory) {
  // A loop closure moves every map point with its scan and refills the table in place
  // (MapStore::move_points). The result must be the map a fresh append_unchecked gives:
  // the same points in the same order, the same answers, and inserts after it alike;
  // also when the moved points need more cells than the table holds (it doubles) and
  // when some are not finite (dropped).
  std::mt19937 rng(17);
  const double d_min = 0.02;
  SparsePointMap map(d_min);
  for (int s = 0; s < 8; ++s) map.insert(random_scan(rng, 2500, 1.0f, Point3f(0.2f * s, -0.5f, 0.0f)));
  const Eigen::Matrix3f R = Eigen::AngleAxisf(0.3f, Eigen::Vector3f(0.2f, 0.3f, 1.0f).normalized()).toRotationMatrix();
  for (const float grow : {1.0f, 6.0f}) {
    std::vector<Point3f> moved;
    for (const Point3f& p : map.points()) moved.push_back(grow * (R * p) + Point3f(0.4f, -0.1f, 0.05f));
    moved.push_back(Point3f(std::numeric_limits<float>::quiet_NaN(), 0.0f, 0.0f));
    SparsePointMap fresh(d_min);
    fresh.append_unchecked(moved);
    const std::size_t capacity_before = map.table_capacity();
    map.replace_unchecked(moved);
    ASSERT_EQ(map.size(), moved.size() - 1) << "grow " << grow;
    ASSERT_EQ(map.size(), fresh.size());
    for (std::size_t i = 0; i < map.size(); ++i) ASSERT_EQ(map.points()[i], moved[i]) << i;
    EXPECT_EQ(map.cell_count(), fresh.cell_count());
    EXPECT_LE(2 * map.cell_count(), map.table_capacity() + 2);
    if (grow > 1.0f) {
      EXPECT_GT(map.table_capacity(), capacity_before);  // spread out: more cells
    }
    std::vector<Point3f> ref(moved.begin(), moved.end() - 1);
    expect_queries_match(map, ref, rng, Point3f(-1.0f, -1.5f, -1.0f) * grow, 3.0f * grow, 3000);
    const auto scan = random_scan(rng, 2000, 1.5f * grow, Point3f(-0.3f, -0.6f, -0.1f) * grow);
    SparsePointMap fresh_copy = fresh;
    EXPECT_EQ(map.insert(scan, 2).added, fresh_copy.insert(scan, 1).added);
    ASSERT_EQ(map.size(), fresh_copy.size());
    for (std::size_t i = 0; i < map.size(); ++i) ASSERT_EQ(map.points()[i], fresh_copy.points()[i]);
  }
  // Its own storage as the new points is refused (it is cleared before it is read).
  EXPECT_THROW(map.replace_unchecked(map.points()), InvalidArgument);
  EXPECT_THROW(map.replace_unchecked(map.points().subspan(3, 10)), InvalidArgument);
}

TEST(SparsePointMap, InsertIntoACopyLeavesTheOriginalAlone) {
  std::mt19937 rng(11);
  const double d_min = 0.03;
  SparsePointMap map(d_min);
  std::vector<Point3f> ref;
  for (int s = 0; s < 6; ++s) {
    auto pts = random_scan(rng, 600, 0.8f, Point3f(0.1f * s, -0.5f, 0.0f));
    map.insert(pts);
    brute_insert(ref, pts, static_cast<float>(d_min));
  }
  const bool was_migrating = map.table_migrating();
  SparsePointMap copy = map;
  auto scan = random_scan(rng, 3000, 1.2f, Point3f(-0.2f, -0.6f, -0.1f));
  std::vector<Point3f> ref_copy = ref;
  const auto r = copy.insert(scan, 2);
  brute_insert(ref_copy, scan, static_cast<float>(d_min));
  ASSERT_EQ(copy.size(), ref_copy.size());
  EXPECT_EQ(r.added, ref_copy.size() - ref.size());
  for (std::size_t i = 0; i < ref_copy.size(); ++i) ASSERT_EQ(copy.points()[i], ref_copy[i]);
  // The original: unchanged, and still answers like its own reference.
  ASSERT_EQ(map.size(), ref.size());
  EXPECT_EQ(map.table_migrating(), was_migrating);
  expect_queries_match(map, ref, rng, Point3f(-0.3f, -0.7f, -0.2f), 1.5f, 1000);
  // The same scan into the original gives the same result as into the copy.
  map.insert(scan, 1);
  ASSERT_EQ(map.size(), copy.size());
  for (std::size_t i = 0; i < map.size(); ++i) ASSERT_EQ(map.points()[i], copy.points()[i]);
  // Copy assignment over a used map, then clear() of the source.
  SparsePointMap other(d_min);
  other = copy;
  copy.clear();
  EXPECT_EQ(copy.size(), 0u);
  EXPECT_FALSE(copy.has_point_within_min_dist(map.points()[0]));
  EXPECT_TRUE(other.has_point_within_min_dist(map.points()[0]));
}

TEST(SparsePointMap, CrowdedCellSpillsIntoMoreBuckets) {
  // append_unchecked has no density bound, so one cell (edge 2·d_min = 0.2) can
  // hold many points: 23 points fill five buckets of five. Each must be found,
  // and a point just outside d_min of all of them must not be.
  SparsePointMap map(0.1);
  std::vector<Point3f> pts;
  for (int i = 0; i < 23; ++i) pts.emplace_back(0.01f + 0.008f * static_cast<float>(i), 0.05f, 0.05f);
  map.append_unchecked(pts);
  EXPECT_EQ(map.cell_count(), 1u);
  for (const Point3f& p : pts) EXPECT_TRUE(map.has_point_within_min_dist(p + Point3f(0, 0.09f, 0)));
  // Only the last point (x = 0.186) is within 0.1 of (0.27, 0.05, 0.05) in x.
  EXPECT_TRUE(map.has_point_within_min_dist(Point3f(0.27f, 0.05f, 0.05f)));
  EXPECT_FALSE(map.has_point_within_min_dist(Point3f(0.30f, 0.05f, 0.05f)));
  // The first point alone is within 0.1 of x = -0.085.
  EXPECT_TRUE(map.has_point_within_min_dist(Point3f(-0.085f, 0.05f, 0.05f)));
  std::vector<Point3f> scan{Point3f(0.30f, 0.05f, 0.05f), Point3f(0.1f, 0.1f, 0.1f)};
  EXPECT_EQ(map.insert(scan).added, 1u);
}

TEST(SparsePointMap, NegativeCellBordersBothSides) {
  // Points exactly on cell borders (multiples of 2·d_min = 0.5 below zero) and
  // pairs across them, at just under and exactly d_min.
  SparsePointMap map(0.25);
  std::vector<Point3f> border{Point3f(-0.5f, -1.0f, -1.5f)};
  map.insert(border);
  for (int axis = 0; axis < 3; ++axis) {
    for (float sign : {-1.0f, 1.0f}) {
      Point3f in = border[0], at = border[0];
      in[axis] += sign * 0.2499f;
      at[axis] += sign * 0.25f;
      EXPECT_TRUE(map.has_point_within_min_dist(in)) << axis << " " << sign;
      EXPECT_FALSE(map.has_point_within_min_dist(at)) << axis << " " << sign;
    }
  }
  // A diagonal neighbour across three borders at once.
  EXPECT_TRUE(map.has_point_within_min_dist(border[0] + Point3f(0.14f, 0.14f, 0.14f)));
  EXPECT_TRUE(map.has_point_within_min_dist(border[0] - Point3f(0.14f, 0.14f, 0.14f)));
  EXPECT_FALSE(map.has_point_within_min_dist(border[0] - Point3f(0.15f, 0.15f, 0.15f)));
}

}  // namespace
}  // namespace rescuemap
