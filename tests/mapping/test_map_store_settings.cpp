// MapStore: the map a Mapper registers against. The backend name and the search
// settings are checked without building an index; clear() empties the store and
// keeps its index object, and a cleared store merged again answers exactly as a
// new one (the rebuild after a loop closure relies on it); MapperParams::search
// reaches the index (leaf size) through the profile key search.leaf_size.
#include <random>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "icp/planes_scene.hpp"
#include "rescuemap/config/schema.hpp"
#include "rescuemap/core/error.hpp"
#include "rescuemap/icp/icp.hpp"
#include "rescuemap/mapping/map_store.hpp"
#include "rescuemap/mapping/mapper.hpp"
#include "rescuemap/mapping/mapper_schema.hpp"
#include "rescuemap/search/incremental_index.hpp"
#include "rescuemap/search/kdtree.hpp"

namespace rescuemap {
namespace map_store_tests {

std::vector<Point3f> random_cloud(unsigned seed, std::size_t n) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> u(-2.0f, 2.0f);
  std::vector<Point3f> pts(n);
  for (Point3f& p : pts) p = Point3f(u(rng), u(rng), 0.5f * u(rng));
  return pts;
}

// The one call of MapStore::merge (scan 0's points): the loop-closure work on main
// gives merge() an owner argument, which is then added here only.
void merge_scan(MapStore& store, const std::vector<Point3f>& points) { store.merge(points, 0); }

// Index and distance of the nearest map point for each query.
std::vector<std::pair<std::uint32_t, float>> answers(const RegistrationTarget& t, const std::vector<Point3f>& queries) {
  std::vector<std::pair<std::uint32_t, float>> out;
  for (const Point3f& q : queries) {
    const Neighbor nb = t.index->nearest(q, 0.5f);
    out.emplace_back(nb.index, nb.sq_dist);
  }
  return out;
}

TEST(MapStore, RefusesBadNamesAndSettingsUpFront) {
  MapStoreParams p;
  p.backend = "kd-tree";
  try {
    MapStore s(p);
    FAIL() << "unknown backend accepted";
  } catch (const InvalidArgument& e) {
    EXPECT_NE(std::string(e.what()).find("kd-tree"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("kdtree"), std::string::npos) << e.what();  // the valid names
  }
  p.backend = "kdtree";
  p.search.leaf_size = 999;
  try {
    MapStore s(p);
    FAIL() << "leaf_size 999 accepted";
  } catch (const InvalidArgument& e) {
    EXPECT_NE(std::string(e.what()).find("search.leaf_size = 999 is out of range [0, 256]"), std::string::npos)
        << e.what();
  }
  p.search = {};
  for (const std::string& n : nn_backend_known_names()) {
    p.backend = n;
    if (nn_backend_available(n))
      EXPECT_NO_THROW(MapStore{p}) << n;
    else
      EXPECT_THROW(MapStore{p}, Unavailable) << n;
  }
}

TEST(MapStore, ClearedStoreMergedAgainAnswersAsANewOne) {
  const std::vector<Point3f> a = random_cloud(1, 3000), b = random_cloud(2, 3000), q = random_cloud(3, 500);
  IcpParams icp;
  for (const char* backend : {"incremental", "kdtree", "nanoflann"}) {
    for (bool sparse : {true, false}) {
      MapStoreParams p;
      p.backend = backend;
      p.sparse = sparse;
      p.sparse_min_dist = 0.05;
      MapStore fresh(p);
      merge_scan(fresh, a);
      merge_scan(fresh, b);
      const auto want = answers(fresh.target(icp), q);
      const std::size_t want_size = fresh.size();

      MapStore reused(p);
      merge_scan(reused, b);  // other contents first
      (void)reused.target(icp);
      const std::uint64_t v = reused.version();
      const NearestNeighborIndex* index_before = reused.target(icp).index;
      reused.clear();
      EXPECT_EQ(reused.size(), 0u) << backend;
      EXPECT_TRUE(reused.points().empty()) << backend;
      EXPECT_GT(reused.version(), v) << backend;  // targets of the old contents are stale
      merge_scan(reused, a);
      merge_scan(reused, b);
      const RegistrationTarget& t = reused.target(icp);
      EXPECT_EQ(t.index, index_before) << backend << ": clear() keeps the index object";
      EXPECT_EQ(reused.size(), want_size) << backend << " sparse " << sparse;
      EXPECT_EQ(answers(t, q), want) << backend << " sparse " << sparse;
    }
  }
}

TEST(MapStore, MapperSearchSettingsReachTheIndex) {
  MapperParams mp;
  config::set_value(mapper_schema(), mp, "search.leaf_size", "7");
  EXPECT_EQ(mp.search.leaf_size, 7);
  EXPECT_NO_THROW(mp.validate());
  MapperParams bad = mp;
  bad.search.checks = 0;
  try {
    bad.validate();
    FAIL() << "search.checks = 0 accepted";
  } catch (const InvalidArgument& e) {
    EXPECT_NE(std::string(e.what()).find("search.checks = 0 is out of range [1, 1e6]"), std::string::npos) << e.what();
  }
  EXPECT_THROW(Mapper{bad}, InvalidArgument);

  const std::vector<Point3f> a = random_cloud(4, 2000);
  MapStoreParams p;
  p.backend = "kdtree";
  p.search = mp.search;
  MapStore kd(p);
  merge_scan(kd, a);
  const auto* tree = dynamic_cast<const KdTree*>(kd.target(IcpParams{}).index);
  ASSERT_NE(tree, nullptr);
  EXPECT_EQ(tree->params().leaf_size, 7);
  p.backend = "incremental";
  MapStore inc(p);
  merge_scan(inc, a);
  const auto* grid = dynamic_cast<const IncrementalIndex*>(inc.target(IcpParams{}).index);
  ASSERT_NE(grid, nullptr);
  EXPECT_EQ(grid->params().leaf_size, 7);
  p.search = {};  // 0 = each backend's own default
  MapStore inc_default(p);
  merge_scan(inc_default, a);
  EXPECT_EQ(dynamic_cast<const IncrementalIndex*>(inc_default.target(IcpParams{}).index)->params().leaf_size,
            IncrementalIndexParams{}.leaf_size);
  // The pairwise index too (ScanTargetCache).
  ScanTargetCache cache("kdtree", mp.search);
  const auto* pair_tree = dynamic_cast<const KdTree*>(cache.target(0, a, IcpParams{}).index);
  ASSERT_NE(pair_tree, nullptr);
  EXPECT_EQ(pair_tree->params().leaf_size, 7);
}

// VGICP through the pairwise cache: the scan's cubes are fused once and kept while the
// same scan is asked for, and registering onto them is what icp() does onto the scan's
// points (it fuses the same cubes itself, on every call).
TEST(ScanTargetCache, KeepsTheScansVgicpCubes) {
  test_scenes::PlanesScene s;
  test_scenes::fill_planes_scene(s, 3, 1.0);
  IcpParams p;
  p.minimizer = MinimizerKind::kVgicp;
  p.max_dist = 0.3;
  p.max_iterations = 30;
  ScanTargetCache cache("kdtree", SearchParams{});
  const RegistrationTarget& t1 = cache.target(0, s.target, p);
  EXPECT_GT(t1.min_match_dist, 0.0);                 // a target of cube distributions
  EXPECT_LT(t1.points.size(), s.target.size() / 2);  // one mean per cube
  EXPECT_EQ(t1.covariances.size(), t1.points.size());
  const Point3f* means = t1.points.data();
  const std::size_t cubes = t1.points.size();
  const RegistrationTarget& t2 = cache.target(0, s.target, p);
  EXPECT_EQ(t2.points.data(), means);  // kept, not fused again
  EXPECT_EQ(t2.points.size(), cubes);
  const IcpResult cached = icp(t2, s.source, Transform::Identity(), p);
  RegistrationTarget plain;
  plain.index = &s.index;
  plain.points = s.target;
  const IcpResult direct = icp(plain, s.source, Transform::Identity(), p);
  EXPECT_TRUE(cached.T_target_source.matrix().isApprox(direct.T_target_source.matrix(), 1e-6))
      << cached.T_target_source.matrix() << "\n" << direct.T_target_source.matrix();
  EXPECT_LT((s.T_true.inverse() * cached.T_target_source).translation().norm(), 0.01);
  // Another cube edge, or another scan: fused anew.
  p.vgicp_resolution = 0.5;
  const RegistrationTarget& t3 = cache.target(0, s.target, p);
  EXPECT_DOUBLE_EQ(t3.min_match_dist, 0.5);
  const std::vector<Point3f> half(s.target.begin(), s.target.begin() + static_cast<std::ptrdiff_t>(s.target.size() / 2));
  const RegistrationTarget& t4 = cache.target(1, half, p);
  EXPECT_LE(t4.points.size(), t3.points.size());
  // Point-to-point from the same cache: the scan's points again.
  p.minimizer = MinimizerKind::kSvd;
  EXPECT_EQ(cache.target(1, half, p).points.size(), half.size());
}

}  // namespace map_store_tests
}  // namespace rescuemap
