// The incremental index: exact after many add() calls, insertion-order indices.

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <initializer_list>
#include <random>
#include <span>
#include <string>

#include "rescuemap/core/error.hpp"
#include "rescuemap/search/incremental_index.hpp"
#include "rescuemap/search/kdtree.hpp"
#include "search_test_util.hpp"

namespace rescuemap {
namespace {

using testing::expect_knn_matches;
using testing::expect_nearest_matches;
using testing::expect_radius_matches;
using testing::uniform_points;

TEST(IncrementalIndex, ManyAddsEqualBruteOnTheUnion) {
  IncrementalIndex index;
  std::vector<Point3f> all;
  std::mt19937 rng(5);
  for (int scan = 0; scan < 30; ++scan) {
    // A robot driving along x: each batch is a blob shifted a bit further, with
    // overlap (dense re-visits) and some duplicates of old points.
    auto batch = uniform_points(500 + 97 * static_cast<std::size_t>(scan), 100 + static_cast<unsigned>(scan), 0.5F);
    for (auto& p : batch) p.x() += 0.2F * static_cast<float>(scan);
    for (int d = 0; d < 20 && !all.empty(); ++d) batch.push_back(all[rng() % all.size()]);
    index.add(batch);
    all.insert(all.end(), batch.begin(), batch.end());
    ASSERT_EQ(index.size(), all.size());
    if (scan % 7 == 3 || scan == 29) {
      BruteForceIndex brute;
      brute.build(all);
      auto queries = uniform_points(300, 900 + static_cast<unsigned>(scan), 1.0F);
      for (auto& q : queries) q.x() += 0.1F * static_cast<float>(scan);
      for (std::size_t i = 0; i < all.size(); i += 211) queries.push_back(all[i]);
      for (const float md : {0.01F, 0.1F, std::numeric_limits<float>::infinity()})
        expect_nearest_matches(index, brute, queries, md, "scan " + std::to_string(scan));
      queries.resize(60);
      expect_knn_matches(index, brute, queries, 8, 0.2F, "incremental");
      expect_radius_matches(index, brute, queries, 0.05F, 0, "incremental");
      expect_radius_matches(index, brute, queries, 0.05F, 5, "incremental");
    }
  }
  // Indices are insertion order, points() returns them in that order.
  ASSERT_EQ(index.points().size(), all.size());
  for (std::size_t i = 0; i < all.size(); i += 101) EXPECT_EQ(index.points()[i], all[i]);
  const Neighbor nb = index.nearest(all[1234], 0.0F);
  ASSERT_TRUE(nb.found());
  EXPECT_EQ(nb.sq_dist, 0.0F);
  EXPECT_EQ(index.points()[nb.index], all[1234]);
  // Cells stay small (0.2 m cells over blobs of ~1 m): no cell holds a large share.
  EXPECT_GT(index.cell_count(), 200U);
  EXPECT_GT(index.leaf_count(), index.cell_count());
  EXPECT_LT(index.max_cell_points(), all.size() / 50);
}

TEST(IncrementalIndex, BuildClearsAndBatchMatchesSingle) {
  IncrementalIndex index;
  index.add(uniform_points(1000, 1));
  const auto pts = uniform_points(20000, 2);
  index.build(pts);
  EXPECT_EQ(index.size(), pts.size());
  const auto queries = uniform_points(3000, 3);
  std::vector<Neighbor> one(queries.size()), two(queries.size());
  index.nearest_batch(queries, 0.05F, one, 1);
  index.nearest_batch(queries, 0.05F, two, 2);
  KdTree tree;
  tree.build(pts);
  for (std::size_t i = 0; i < queries.size(); ++i) {
    ASSERT_EQ(one[i].index, two[i].index);
    const Neighbor t = tree.nearest(queries[i], 0.05F);
    ASSERT_EQ(one[i].found(), t.found()) << i;
    if (t.found()) {
      ASSERT_EQ(one[i].sq_dist, t.sq_dist) << i;
    }
  }
}

TEST(IncrementalIndex, AddingNothingOrDuplicatesOnly) {
  IncrementalIndex index;
  index.add(std::vector<Point3f>{});
  EXPECT_EQ(index.size(), 0U);
  EXPECT_THROW(index.nearest(Point3f(0, 0, 0), 1.0F), std::logic_error);
  std::vector<Point3f> same(5000, Point3f(1, 2, 3));
  index.add(same);
  index.add(same);
  EXPECT_EQ(index.size(), 10000U);
  const Neighbor nb = index.nearest(Point3f(1, 2, 3.5F), 1.0F);
  ASSERT_TRUE(nb.found());
  EXPECT_FLOAT_EQ(nb.sq_dist, 0.25F);
  std::vector<Neighbor> out;
  index.radius(Point3f(1, 2, 3), 0.0F, 0, out);
  EXPECT_EQ(out.size(), 10000U);
  const float nan = std::numeric_limits<float>::quiet_NaN();
  EXPECT_THROW(index.add(std::vector<Point3f>{Point3f(nan, 0, 0)}), InvalidArgument);
  EXPECT_EQ(index.size(), 10000U);  // a rejected batch adds nothing
}

TEST(IncrementalIndex, ParamsAreValidated) {
  IncrementalIndexParams p;
  p.leaf_size = 0;
  EXPECT_THROW(IncrementalIndex{p}, InvalidArgument);
  p.leaf_size = 257;
  EXPECT_THROW(IncrementalIndex{p}, InvalidArgument);
  IncrementalIndexParams c;
  c.cell_size = 0.0;
  EXPECT_THROW(IncrementalIndex{c}, InvalidArgument);
  c.cell_size = 2e4;
  EXPECT_THROW(IncrementalIndex{c}, InvalidArgument);
}

// The cell size only couples to speed: queries far larger or far smaller than a
// cell, unbounded ones, queries outside the occupied cells, points exactly on
// cell faces and negative coordinates are all exact.
TEST(IncrementalIndex, ExactForAnyCellSizeAndDistance) {
  std::vector<Point3f> pts = uniform_points(2500, 61, 1.5F);
  for (int i = 0; i < 400; ++i) {  // on the faces of 0.1 m and 0.25 m cells
    const float a = 0.05F * static_cast<float>(i % 21 - 10);
    const float b = 0.25F * static_cast<float>(i / 21 % 9 - 4);
    pts.push_back(Point3f(a, b, 0.1F * static_cast<float>(i % 7 - 3)));
  }
  BruteForceIndex brute;
  brute.build(pts);
  auto queries = uniform_points(250, 62, 2.0F);
  for (std::size_t i = 0; i < pts.size(); i += 37) queries.push_back(pts[i]);
  queries.push_back(Point3f(30, -40, 50));  // far outside the occupied cells
  const float inf = std::numeric_limits<float>::infinity();
  const float mds[] = {0.0F, 0.004F, 0.1F, 0.8F, inf};
  std::vector<std::vector<Neighbor>> truth;  // brute force once per bound
  for (const float md : mds) {
    truth.emplace_back(queries.size());
    for (std::size_t i = 0; i < queries.size(); ++i) truth.back()[i] = brute.nearest(queries[i], md);
  }
  for (const double cell : {0.03, 0.1, 0.37, 5.0}) {
    for (const int leaf : {1, 200}) {  // leaf blocks hold 64: 200 acts as 64, 1 as 2 (the deepest trees)
      IncrementalIndexParams p;
      p.cell_size = cell;
      p.leaf_size = leaf;
      IncrementalIndex index(p);
      index.add(std::span<const Point3f>(pts.data(), 1000));
      index.add(std::span<const Point3f>(pts.data() + 1000, pts.size() - 1000));
      const std::string what = "cell " + std::to_string(cell) + " leaf " + std::to_string(leaf);
      for (std::size_t m = 0; m < std::size(mds); ++m) expect_nearest_matches(index, truth[m], queries, mds[m], what);
      const std::vector<Point3f> few(queries.begin(), queries.begin() + 40);
      expect_knn_matches(index, brute, few, 7, inf, what);
      expect_radius_matches(index, brute, few, 0.3F, 0, what);
    }
  }
}

TEST(IncrementalIndex, RefusesPointsBeyondTheCellRange) {
  IncrementalIndexParams p;
  p.cell_size = 0.001;  // 2^20 cells of 1 mm: +-1048 m
  IncrementalIndex index(p);
  index.add(std::vector<Point3f>{Point3f(1000, 0, 0)});
  EXPECT_THROW(index.add(std::vector<Point3f>{Point3f(0, -1100, 0)}), InvalidArgument);
  EXPECT_EQ(index.size(), 1U);
  EXPECT_EQ(index.cell_count(), 1U);
  EXPECT_EQ(index.max_cell_points(), 1U);
}

// Duplicates mixed with distinct points: leaves of equal points become block
// chains, and a chain is split again once a distinct point reaches it.
TEST(IncrementalIndex, DuplicateChainsSplitWhenDistinctPointsArrive) {
  IncrementalIndex index;
  std::vector<Point3f> all;
  std::mt19937 rng(71);
  std::uniform_real_distribution<float> u(-0.05F, 0.05F);
  for (int batch = 0; batch < 12; ++batch) {
    std::vector<Point3f> b(300 + 50 * static_cast<std::size_t>(batch), Point3f(0.01F, 0.02F, 0.03F));
    for (int i = 0; i < 40; ++i) b.push_back(Point3f(0.01F + u(rng), 0.02F + u(rng), 0.03F));  // same z: a plane
    b.push_back(Point3f(0.01F, 0.02F, 0.03F + 1e-6F));  // a near-duplicate
    std::shuffle(b.begin(), b.end(), rng);
    index.add(b);
    all.insert(all.end(), b.begin(), b.end());
  }
  BruteForceIndex brute;
  brute.build(all);
  auto queries = uniform_points(200, 72, 0.1F);
  queries.push_back(Point3f(0.01F, 0.02F, 0.03F));
  queries.push_back(Point3f(0.01F, 0.02F, 0.03F + 2e-6F));
  for (const float md : {0.0F, 1e-6F, 0.01F, std::numeric_limits<float>::infinity()})
    expect_nearest_matches(index, brute, queries, md, "duplicates");
  const std::vector<Point3f> few(queries.end() - 12, queries.end());
  expect_knn_matches(index, brute, few, 50, 0.02F, "duplicates");
  expect_radius_matches(index, brute, few, 0.001F, 0, "duplicates");
  expect_radius_matches(index, brute, few, 0.001F, 7, "duplicates");
}

// One point per add, sorted along lines (a scan line sweeping through cells):
// the bintree splits keep the cell trees shallow (median splits of the leaf's
// points made a vine here, one level per leaf).
TEST(IncrementalIndex, SweptScanLinesStayShallowAndExact) {
  IncrementalIndexParams p;
  p.leaf_size = 8;
  IncrementalIndex index(p);
  std::vector<Point3f> all;
  for (int line = 0; line < 6; ++line)
    for (int i = 0; i < 2000; ++i) {
      const Point3f q(-0.3F + 0.0003F * static_cast<float>(i), 0.01F * static_cast<float>(line), 0.05F);
      index.add(std::span<const Point3f>(&q, 1));
      all.push_back(q);
    }
  EXPECT_EQ(index.size(), all.size());
  // 12,000 points on 0.6 m of six lines, 8 per leaf: a balanced tree is ~11
  // deep; a vine would be ~1,500 deep.
  EXPECT_LT(index.depth(), 40U);
  BruteForceIndex brute;
  brute.build(all);
  auto queries = uniform_points(300, 81, 0.35F);
  for (std::size_t i = 0; i < all.size(); i += 97) queries.push_back(all[i] + Point3f(0, 0.001F, 0));
  for (const float md : {0.002F, 0.05F, std::numeric_limits<float>::infinity()})
    expect_nearest_matches(index, brute, queries, md, "sweep");
  const std::vector<Point3f> few(queries.begin(), queries.begin() + 40);
  expect_knn_matches(index, brute, few, 5, 0.1F, "sweep");
}

// Queries exactly on cell faces, edges and corners (0.2 m cells), and points
// there too, on both sides of the origin; bounds of exactly one cell and of
// exactly the distance to a point.
TEST(IncrementalIndex, QueriesOnCellBordersAreExact) {
  std::vector<Point3f> pts;
  std::vector<Point3f> queries;
  std::mt19937 rng(91);
  std::uniform_int_distribution<int> k(-5, 5);
  std::uniform_real_distribution<float> jitter(-0.01F, 0.01F);
  for (int i = 0; i < 3000; ++i) {
    const Point3f face(0.2F * static_cast<float>(k(rng)), 0.2F * static_cast<float>(k(rng)) + jitter(rng),
                       0.2F * static_cast<float>(k(rng)) + jitter(rng));
    pts.push_back(i % 3 == 0 ? face : Point3f(face.y(), face.x(), face.z()));
  }
  for (int i = 0; i < 400; ++i) {
    const Point3f corner(0.2F * static_cast<float>(k(rng)), 0.2F * static_cast<float>(k(rng)),
                         0.2F * static_cast<float>(k(rng)));
    queries.push_back(i % 2 == 0 ? corner : corner + Point3f(0, 0, jitter(rng)));
  }
  IncrementalIndex index;
  for (std::size_t b = 0; b < pts.size(); b += 250)
    index.add(std::span<const Point3f>(pts.data() + b, std::min<std::size_t>(250, pts.size() - b)));
  BruteForceIndex brute;
  brute.build(pts);
  for (const float md : {0.0F, 0.01F, 0.2F, 0.35F, 1.0F}) expect_nearest_matches(index, brute, queries, md, "borders");
  const std::vector<Point3f> few(queries.begin(), queries.begin() + 60);
  expect_knn_matches(index, brute, few, 10, 0.2F, "borders");
  expect_radius_matches(index, brute, few, 0.2F, 0, "borders");
  expect_radius_matches(index, brute, few, 0.2F, 3, "borders");
}

// Large coordinates: floor(p / cell) rounds, so points sit a few ulps outside
// their cell's faces (the margin and the median fallback of the splits).
TEST(IncrementalIndex, LargeCoordinatesNearTheRangeLimit) {
  IncrementalIndexParams p;
  p.cell_size = 0.001;  // +-1048 m
  IncrementalIndex index(p);
  std::vector<Point3f> pts;
  std::mt19937 rng(101);
  std::uniform_int_distribution<int> cell(1000000, 1000040);
  std::uniform_int_distribution<int> ulps(-3, 3);
  for (int i = 0; i < 4000; ++i) {
    float x = static_cast<float>(cell(rng)) * 0.001F;
    for (int u = ulps(rng); u != 0; u += u > 0 ? -1 : 1) x = std::nextafter(x, u > 0 ? 2e3F : -2e3F);
    pts.push_back(Point3f(x, -x + 0.0005F * static_cast<float>(i % 7), 0.001F * static_cast<float>(i % 5)));
  }
  index.add(std::span<const Point3f>(pts.data(), 2000));
  index.add(std::span<const Point3f>(pts.data() + 2000, 2000));
  BruteForceIndex brute;
  brute.build(pts);
  std::vector<Point3f> queries;
  for (std::size_t i = 0; i < pts.size(); i += 13) queries.push_back(pts[i] + Point3f(0.0003F, 0, 0));
  for (const float md : {0.0005F, 0.003F, std::numeric_limits<float>::infinity()})
    expect_nearest_matches(index, brute, queries, md, "large coordinates");
}

TEST(IncrementalIndex, MovedIndexKeepsItsPoints) {
  const auto pts = uniform_points(5000, 111);
  IncrementalIndex a;
  a.add(pts);
  IncrementalIndex b(std::move(a));
  EXPECT_EQ(b.size(), pts.size());
  EXPECT_EQ(b.points()[17], pts[17]);
  IncrementalIndex c;
  c.add(uniform_points(10, 112));
  c = std::move(b);
  EXPECT_EQ(c.size(), pts.size());
  const Neighbor nb = c.nearest(pts[4321], 0.0F);
  ASSERT_TRUE(nb.found());
  EXPECT_EQ(c.points()[nb.index], pts[4321]);
  c.clear();
  EXPECT_EQ(c.size(), 0U);
  EXPECT_THROW(c.nearest(pts[0], 1.0F), std::logic_error);
}

// nearest_batch_hinted against brute force with every hint quality: the answer
// (or a random point where there is none), random points with some kNone, all
// kNone, and one out-of-range index; a hint may only prune, never change a result.
void expect_hinted_batch_exact(const NearestNeighborIndex& index, const std::vector<Point3f>& pts,
                               std::uint32_t seed, std::initializer_list<int> thread_counts) {
  BruteForceIndex brute;
  brute.build(pts);
  const auto queries = uniform_points(2000, seed);
  std::vector<Neighbor> truth(queries.size());
  for (std::size_t i = 0; i < queries.size(); ++i) truth[i] = brute.nearest(queries[i], 0.08F);
  std::mt19937 rng(seed + 1);
  std::vector<std::uint32_t> good(queries.size()), bad(queries.size()), none(queries.size(), Neighbor::kNone);
  for (std::size_t i = 0; i < queries.size(); ++i) {
    good[i] = truth[i].found() ? truth[i].index : static_cast<std::uint32_t>(rng() % pts.size());
    bad[i] = i % 3 == 0 ? Neighbor::kNone : static_cast<std::uint32_t>(rng() % pts.size());
  }
  bad[5] = 4000000000U;  // out of range hints are ignored
  for (const auto* hints : {&good, &bad, &none}) {
    for (const int threads : thread_counts) {
      std::vector<Neighbor> out(queries.size());
      index.nearest_batch_hinted(queries, *hints, 0.08F, out, threads);
      for (std::size_t i = 0; i < queries.size(); ++i) {
        ASSERT_EQ(out[i].found(), truth[i].found()) << index.name() << " query " << i;
        if (truth[i].found()) {
          ASSERT_EQ(out[i].sq_dist, truth[i].sq_dist) << index.name() << " query " << i;
        }
      }
    }
  }
  std::vector<Neighbor> out(queries.size());
  EXPECT_THROW(index.nearest_batch_hinted(queries, std::vector<std::uint32_t>(3), 0.08F, out, 1), InvalidArgument);
}

TEST(IncrementalIndex, HintedBatchIsExactWithGoodAndBadHints) {
  const auto pts = uniform_points(20000, 121);
  IncrementalIndex index;
  index.add(std::span<const Point3f>(pts.data(), 12000));
  index.add(std::span<const Point3f>(pts.data() + 12000, 8000));
  expect_hinted_batch_exact(index, pts, 122, {1, 2});
}

TEST(KdTree, HintedBatchIsExactWithGoodAndBadHints) {
  const auto pts = uniform_points(20000, 31);
  KdTree tree;
  tree.build(pts);
  expect_hinted_batch_exact(tree, pts, 32, {2});
  KdTreeParams climb_params;  // the cached kd-tree's climb from the hint's leaf
  climb_params.start_at_hint_leaf = true;
  climb_params.leaf_size = 5;
  KdTree climb(climb_params);
  climb.build(pts);
  expect_hinted_batch_exact(climb, pts, 32, {2});
}

TEST(KdTree, MortonOrderAndNoChainGiveTheSameDistances) {
  const auto pts = uniform_points(10000, 41);
  const auto queries = uniform_points(3000, 42);
  KdTreeParams a, b, c;
  b.sort_queries = true;
  b.chain_hints = false;
  c.start_at_hint_leaf = true;  // the cached kd-tree's climb from the previous answer's leaf
  c.leaf_size = 13;              // leaves padded to 16 slots
  KdTree ta(a), tb(b), tc(c);
  ta.build(pts);
  tb.build(pts);
  tc.build(pts);
  std::vector<Neighbor> ra(queries.size()), rb(queries.size()), rc(queries.size());
  ta.nearest_batch(queries, 0.1F, ra, 1);
  tb.nearest_batch(queries, 0.1F, rb, 2);
  tc.nearest_batch(queries, 0.1F, rc, 1);
  for (std::size_t i = 0; i < queries.size(); ++i) {
    ASSERT_EQ(ra[i].found(), rb[i].found());
    ASSERT_EQ(ra[i].sq_dist, rb[i].sq_dist);
    ASSERT_EQ(ra[i].found(), rc[i].found());
    ASSERT_EQ(ra[i].sq_dist, rc[i].sq_dist);
  }
  KdTreeParams bad;
  bad.leaf_size = 0;
  EXPECT_THROW(KdTree{bad}, InvalidArgument);
}

}  // namespace
}  // namespace rescuemap
