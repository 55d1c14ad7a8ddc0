// The map store: which scan each point came from, and moving the points with their
// scans after a loop closure (MapStore::move_points) against the definition
// p' = T_new · T_old⁻¹ · p for every kept point; the index answers for the moved points.

#include <algorithm>
#include <cmath>
#include <random>
#include <vector>

#include <gtest/gtest.h>

#include "rescuemap/core/error.hpp"
#include "rescuemap/core/rotation.hpp"
#include "rescuemap/mapping/map_store.hpp"

namespace rescuemap {
namespace {

std::vector<Point3f> store_test_scan(std::mt19937& rng, std::size_t n) {
  std::uniform_real_distribution<float> u(-2.0f, 2.0f);
  std::vector<Point3f> pts(n);
  for (auto& p : pts) p = Point3f(u(rng), u(rng), 0.2f * u(rng));
  return pts;
}

std::vector<Point3f> moved_by(const Transform& T, std::vector<Point3f> pts) {
  transform_in_place(T, pts);
  return pts;
}

class MapStoreMove : public ::testing::TestWithParam<bool> {};  // sparse or dense

TEST_P(MapStoreMove, PointsFollowTheirScansCorrection) {
  std::mt19937 rng(3);
  MapStoreParams mp;
  mp.sparse = GetParam();
  mp.sparse_min_dist = 0.05;
  mp.backend = "kdtree";
  MapStore store(mp);
  const int n_scans = 4;
  std::vector<std::vector<Point3f>> scans;
  std::vector<Transform> old_pose, new_pose;
  for (int k = 0; k < n_scans; ++k) {
    scans.push_back(store_test_scan(rng, 3000));
    old_pose.push_back(make_transform(rotation_from_rpy(0, 0, 0.1 * k), Eigen::Vector3d(0.5 * k, 0, 0)));
    // A loop correction: the later the scan, the more it moves.
    new_pose.push_back(make_transform(rotation_from_rpy(0.01 * k, 0, 0.1 * k - 0.02 * k),
                                      Eigen::Vector3d(0.5 * k - 0.1 * k, 0.05 * k, 0.01 * k)));
    store.merge(moved_by(old_pose[static_cast<std::size_t>(k)], scans.back()), k);
  }
  const std::vector<Point3f> before(store.points().begin(), store.points().end());
  const std::vector<std::int32_t> owners(store.owners().begin(), store.owners().end());
  ASSERT_EQ(owners.size(), before.size());
  if (!GetParam()) EXPECT_EQ(before.size(), 4u * 3000u);
  else EXPECT_LT(before.size(), 4u * 3000u);  // the density test dropped some
  for (int k = 0; k < n_scans; ++k)
    EXPECT_GT(std::count(owners.begin(), owners.end(), k), 0) << "scan " << k << " kept no point";

  std::vector<Transform> correction;
  for (int k = 0; k < n_scans; ++k)
    correction.push_back(new_pose[static_cast<std::size_t>(k)] * old_pose[static_cast<std::size_t>(k)].inverse());
  const std::uint64_t version = store.version();
  store.move_points(correction);
  EXPECT_GT(store.version(), version);
  ASSERT_EQ(store.points().size(), before.size());
  ASSERT_EQ(store.owners().size(), before.size());
  double worst = 0.0;
  for (std::size_t i = 0; i < before.size(); ++i) {
    EXPECT_EQ(store.owners()[i], owners[i]);
    const Eigen::Vector3d expect = correction[static_cast<std::size_t>(owners[i])] * before[i].cast<double>();
    worst = std::max(worst, (store.points()[i].cast<double>() - expect).norm());
  }
  EXPECT_LT(worst, 1e-5);

  // The index is over the moved points: each one finds itself.
  IcpParams icp;
  const RegistrationTarget& t = store.target(icp);
  ASSERT_EQ(t.points.size(), before.size());
  for (std::size_t i = 0; i < before.size(); i += 97) {
    const Neighbor nb = t.index->nearest(store.points()[i], 1.0f);
    ASSERT_TRUE(nb.found());
    EXPECT_LT(nb.sq_dist, 1e-12f);
  }

  // A later merge is tested against the moved points (sparse: nothing joins on top of them).
  const std::size_t size_before = store.points().size();
  const std::span<const Point3f> added = store.merge(std::vector<Point3f>(store.points().begin(),
                                                                          store.points().begin() + 100), 9);
  if (GetParam()) EXPECT_TRUE(added.empty());
  else EXPECT_EQ(added.size(), 100u);
  EXPECT_EQ(store.owners().size(), store.points().size());
  EXPECT_GE(store.points().size(), size_before);
}

INSTANTIATE_TEST_SUITE_P(SparseAndDense, MapStoreMove, ::testing::Bool());

// The sparse map's table is refilled beside the caller after move_points: whatever the
// store is asked meanwhile (points, a target, a merge, a second move, being moved or
// destroyed) must see the moved points, and nothing may read the copy the refill used
// once it is gone (ASan: an index built over it, then a merge that adds nothing).
TEST(MapStore, TheBackgroundRefillAfterAMoveIsInvisibleToEveryCaller) {
  std::mt19937 rng(5);
  MapStoreParams mp;
  mp.sparse = true;
  mp.sparse_min_dist = 0.05;
  mp.backend = "kdtree";
  auto filled = [&] {
    MapStore store(mp);
    for (int k = 0; k < 3; ++k)
      store.merge(moved_by(make_transform(Eigen::Matrix3d::Identity(), Eigen::Vector3d(1.0 * k, 0, 0)),
                           store_test_scan(rng, 20000)),
                  k);
    return store;
  };
  const std::vector<Transform> shift(3, make_transform(rotation_from_rpy(0, 0, 0.05), Eigen::Vector3d(0.3, -0.2, 0.1)));
  auto expect_moved = [&](const MapStore& store, const std::vector<Point3f>& before, int times) {
    ASSERT_EQ(store.points().size(), before.size());
    for (std::size_t i = 0; i < before.size(); i += 101) {
      Eigen::Vector3d p = before[i].cast<double>();
      for (int t = 0; t < times; ++t) p = shift[0] * p;
      EXPECT_LT((store.points()[i].cast<double>() - p).norm(), 1e-5) << "point " << i;
    }
  };
  IcpParams icp;
  {  // a target over the copy, then a merge that adds nothing: the next target is rebuilt
    MapStore store = filled();
    const std::vector<Point3f> before(store.points().begin(), store.points().end());
    store.move_points(shift);
    expect_moved(store, before, 1);
    const std::size_t n = store.target(icp).points.size();
    EXPECT_EQ(n, before.size());
    const std::vector<Point3f> again(store.points().begin(), store.points().begin() + 50);
    EXPECT_TRUE(store.merge(again, 7).empty());  // on top of the moved points: nothing joins
    const RegistrationTarget& t = store.target(icp);
    ASSERT_EQ(t.points.size(), before.size());
    for (std::size_t i = 0; i < before.size(); i += 211) {
      const Neighbor nb = t.index->nearest(store.points()[i], 1.0f);
      ASSERT_TRUE(nb.found());
      EXPECT_LT(nb.sq_dist, 1e-12f);
    }
  }
  {  // two moves in a row, the store moved while the second refill runs
    MapStore store = filled();
    const std::vector<Point3f> before(store.points().begin(), store.points().end());
    store.move_points(shift);
    store.move_points(shift);
    MapStore moved = std::move(store);
    expect_moved(moved, before, 2);
    // The density test runs against the twice-moved points.
    EXPECT_TRUE(moved.merge(std::vector<Point3f>(moved.points().begin(), moved.points().begin() + 50), 8).empty());
    expect_moved(moved, before, 2);
  }
  {  // cleared, and destroyed, while a refill runs
    MapStore store = filled();
    store.move_points(shift);
    store.clear();
    EXPECT_TRUE(store.points().empty());
    EXPECT_EQ(store.merge(store_test_scan(rng, 100), 0).size(), 100u);
    store.move_points(std::vector<Transform>(1, Transform::Identity()));
  }
}

// The cropped target (MetascanStrategy's crop) holds exactly the map points in the
// ball, answers every query that lies at least max_dist inside the ball with the same
// point as the whole map, is reused for a ball inside it and rebuilt after a merge.
TEST(MapStore, CroppedTargetAnswersLikeTheWholeMapInsideTheBall) {
  std::mt19937 rng(11);
  MapStoreParams mp;
  mp.sparse = false;
  mp.backend = "kdtree";
  MapStore store(mp);
  for (int k = 0; k < 6; ++k)
    store.merge(moved_by(make_transform(Eigen::Matrix3d::Identity(), Eigen::Vector3d(3.0 * k, 0, 0)),
                         store_test_scan(rng, 4000)),
                k);
  const std::vector<Point3f> all(store.points().begin(), store.points().end());
  IcpParams icp;
  const Eigen::Vector3d centre(4.0, 0.5, 0.0);
  const double radius = 3.0;
  const RegistrationTarget& cropped = store.target(icp, centre, radius);
  const std::size_t inside = static_cast<std::size_t>(std::count_if(all.begin(), all.end(), [&](const Point3f& p) {
    return (p.cast<double>() - centre).norm() <= radius;
  }));
  ASSERT_GT(inside, 1000u);
  ASSERT_LT(inside, all.size() / 2);
  EXPECT_EQ(cropped.points.size(), inside);
  EXPECT_EQ(store.cropped_size(), inside);
  const float max_dist = 0.3f;
  std::vector<Point3f> queries;
  std::uniform_real_distribution<float> u(-1.0f, 1.0f);
  while (queries.size() < 2000) {
    // Near the points' slab (|z| <= 0.4), where most queries find a neighbour.
    const Point3f q = centre.cast<float>() + Point3f(u(rng), u(rng), 0.1f * u(rng)) * static_cast<float>(radius);
    if ((q.cast<double>() - centre).norm() <= radius - max_dist) queries.push_back(q);
  }
  std::vector<Neighbor> a(queries.size());
  for (std::size_t k = 0; k < queries.size(); ++k) a[k] = cropped.index->nearest(queries[k], max_dist);
  const std::vector<Point3f> crop_points(cropped.points.begin(), cropped.points.end());
  // A ball inside the last one, on the same map: the same target, nothing rebuilt.
  EXPECT_EQ(&store.target(icp, centre + Eigen::Vector3d(0.5, 0, 0), radius - 0.6).points, &cropped.points);
  EXPECT_EQ(store.cropped_size(), inside);
  const RegistrationTarget& whole = store.target(icp);
  ASSERT_EQ(whole.points.size(), all.size());
  std::size_t found = 0;
  for (std::size_t k = 0; k < queries.size(); ++k) {
    const Neighbor b = whole.index->nearest(queries[k], max_dist);
    ASSERT_EQ(a[k].found(), b.found()) << "query " << k;
    if (!b.found()) continue;
    ++found;
    EXPECT_EQ(a[k].sq_dist, b.sq_dist) << "query " << k;
    EXPECT_EQ(crop_points[a[k].index], all[b.index]) << "query " << k;
  }
  EXPECT_GT(found, queries.size() / 2);
  // After a merge the crop is computed anew; a ball around everything is the whole map.
  store.merge(store_test_scan(rng, 500), 6);
  EXPECT_GT(store.target(icp, centre, radius).points.size(), inside);
  EXPECT_EQ(store.target(icp, centre, 1e6).points.size(), store.points().size());
  EXPECT_THROW(store.target(icp, centre, -1.0), InvalidArgument);
  EXPECT_THROW(store.target(icp, Eigen::Vector3d(NAN, 0, 0), 1.0), InvalidArgument);
}

// GICP's covariances kept per map point (MapStoreParams::covariances): each kept point
// carries the covariance given with it at merge (the sparse map's choice of points
// included), the crop carries the same ones, no target estimates any, and a move turns
// them with their points (C' = R C Rᵀ).
TEST(MapStore, KeptCovariancesFollowTheirPointsThroughMergeCropAndMove) {
  for (const bool sparse : {true, false}) {
    std::mt19937 rng(17);
    MapStoreParams mp;
    mp.sparse = sparse;
    mp.sparse_min_dist = 0.05;
    mp.backend = "kdtree";
    mp.covariances = true;
    MapStore store(mp);
    // Covariance j of scan k encodes its point: the map can then check which input it kept.
    auto tagged = [](const std::vector<Point3f>& pts) {
      std::vector<Covariance3f> c(pts.size());
      for (std::size_t j = 0; j < pts.size(); ++j) {
        c[j] = Covariance3f::Identity();
        c[j](0, 1) = c[j](1, 0) = pts[j].x();
        c[j](0, 2) = c[j](2, 0) = pts[j].y();
        c[j](1, 2) = c[j](2, 1) = pts[j].z();
      }
      return c;
    };
    for (int k = 0; k < 3; ++k) {
      const std::vector<Point3f> pts =
          moved_by(make_transform(Eigen::Matrix3d::Identity(), Eigen::Vector3d(2.0 * k, 0, 0)), store_test_scan(rng, 3000));
      store.merge(pts, k, tagged(pts));
    }
    ASSERT_EQ(store.covariances().size(), store.points().size());
    if (sparse) {
      EXPECT_LT(store.points().size(), 3u * 3000u);
    }
    for (std::size_t i = 0; i < store.points().size(); ++i) {
      const Point3f& p = store.points()[i];
      const Covariance3f& c = store.covariances()[i];
      ASSERT_EQ(Point3f(c(0, 1), c(0, 2), c(1, 2)), p) << (sparse ? "sparse" : "dense") << " point " << i;
    }
    IcpParams icp;
    icp.minimizer = MinimizerKind::kGicp;
    const RegistrationTarget& whole = store.target(icp);
    ASSERT_EQ(whole.covariances.size(), whole.points.size());
    EXPECT_EQ(whole.covariances.data(), store.covariances().data());  // the kept ones, not an estimate
    const RegistrationTarget& crop = store.target(icp, Eigen::Vector3d(2.0, 0, 0), 1.5);
    ASSERT_LT(crop.points.size(), store.points().size());
    ASSERT_EQ(crop.covariances.size(), crop.points.size());
    for (std::size_t i = 0; i < crop.points.size(); ++i)
      ASSERT_EQ(Point3f(crop.covariances[i](0, 1), crop.covariances[i](0, 2), crop.covariances[i](1, 2)),
                crop.points[i]);
    // Point-to-point asks for no features; the kept covariances stay.
    EXPECT_TRUE(store.target(IcpParams{}).covariances.empty());

    const std::vector<Covariance3f> before(store.covariances().begin(), store.covariances().end());
    std::vector<Transform> correction;
    for (int k = 0; k < 3; ++k)
      correction.push_back(make_transform(rotation_from_rpy(0.1 * k, -0.05 * k, 0.3 * k), Eigen::Vector3d(0, k, 0)));
    store.move_points(correction);
    double worst = 0.0;
    for (std::size_t i = 0; i < before.size(); ++i) {
      const Eigen::Matrix3f R = correction[static_cast<std::size_t>(store.owners()[i])].linear().cast<float>();
      worst = std::max(worst, static_cast<double>((store.covariances()[i] - R * before[i] * R.transpose()).norm()));
    }
    EXPECT_LT(worst, 1e-5);
    // A merge without one covariance per point is refused.
    EXPECT_THROW(store.merge(store_test_scan(rng, 10), 3), InvalidArgument);
    store.clear();
    EXPECT_TRUE(store.covariances().empty());
  }
}

// VGICP's cubes in the store: after merges and after a move they are the cubes of the
// kept points and covariances (as a VoxelGaussians built from them at once), and the
// VGICP target is the cubes' (no crop: the ball is ignored).
TEST(MapStore, VgicpCubesAreThoseOfTheKeptPointsAfterMergesAndMoves) {
  std::mt19937 rng(19);
  MapStoreParams mp;
  mp.sparse_min_dist = 0.05;
  mp.backend = "kdtree";
  mp.covariances = true;
  mp.vgicp_resolution = 0.4;
  MapStore store(mp);
  for (int k = 0; k < 3; ++k) {
    const std::vector<Point3f> pts = store_test_scan(rng, 2000);
    store.merge(pts, k, std::vector<Covariance3f>(pts.size(), Covariance3f::Identity() * static_cast<float>(k + 1)));
  }
  IcpParams icp;
  icp.minimizer = MinimizerKind::kVgicp;
  auto same_cubes = [&](const char* when) {
    VoxelGaussians expect(0.4);
    expect.add(store.points(), store.covariances());
    const RegistrationTarget& t = store.target(icp);
    ASSERT_EQ(t.points.size(), expect.size()) << when;
    EXPECT_EQ(t.min_match_dist, 0.4) << when;
    for (std::size_t e = 0; e < expect.size(); ++e) {
      EXPECT_LT((t.points[e] - expect.means()[e]).norm(), 1e-5f) << when << " cube " << e;
      EXPECT_LT((t.covariances[e] - expect.covariances()[e]).norm(), 1e-5f) << when << " cube " << e;
    }
  };
  same_cubes("after the merges");
  EXPECT_EQ(&store.target(icp, Eigen::Vector3d::Zero(), 0.5), &store.target(icp));  // no crop
  std::vector<Transform> correction;
  for (int k = 0; k < 3; ++k)
    correction.push_back(make_transform(rotation_from_rpy(0, 0, 0.2 * k), Eigen::Vector3d(0.3 * k, 0, 0)));
  store.move_points(correction);
  same_cubes("after the move");
  MapStoreParams bad = mp;
  bad.covariances = false;
  EXPECT_THROW(MapStore{bad}, InvalidArgument);
}

// A refused move changes nothing: every owner is checked before any point or covariance
// moves (the move itself runs in parallel blocks).
TEST(MapStore, MoveRefusesAMissingOrNonFiniteCorrection) {
  MapStoreParams mp;
  mp.backend = "kdtree";
  mp.covariances = true;
  MapStore store(mp);
  std::mt19937 rng(5);
  const std::vector<Point3f> a = store_test_scan(rng, 100), b = store_test_scan(rng, 100);
  store.merge(a, 0, std::vector<Covariance3f>(a.size(), Covariance3f::Identity()));
  store.merge(b, 3, std::vector<Covariance3f>(b.size(), Covariance3f::Identity() * 2.0f));
  const std::vector<Point3f> points_before(store.points().begin(), store.points().end());
  const std::vector<Covariance3f> cov_before(store.covariances().begin(), store.covariances().end());
  // Scan 0's correction turns its points and covariances; scan 3 has none.
  std::vector<Transform> short_list(2, make_transform(rotation_from_rpy(0.3, 0.2, 0.1), Eigen::Vector3d(1, 2, 3)));
  EXPECT_THROW(store.move_points(short_list), InvalidArgument);
  ASSERT_EQ(store.points().size(), points_before.size());
  for (std::size_t k = 0; k < points_before.size(); ++k) {
    EXPECT_EQ(store.points()[k], points_before[k]) << k;
    EXPECT_EQ(store.covariances()[k], cov_before[k]) << k;
  }
  std::vector<Transform> bad(4, Transform::Identity());
  bad[1].matrix()(0, 3) = std::nan("");
  EXPECT_THROW(store.move_points(bad), InvalidArgument);
  EXPECT_THROW(store.merge(store_test_scan(rng, 10), -1), InvalidArgument);
}

}  // namespace
}  // namespace rescuemap
