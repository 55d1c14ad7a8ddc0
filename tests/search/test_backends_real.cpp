// Every exact backend against brute force on the real scans in ../shared/data.
// Queries are subsampled to keep the tests fast (also under ASan).

#include <gtest/gtest.h>

#include "common/test_data.hpp"
#include "rescuemap/core/transform.hpp"
#include "rescuemap/io/cloud_io.hpp"
#include "rescuemap/io/pose_io.hpp"
#include "rescuemap/search/factory.hpp"
#include "search_test_util.hpp"

namespace rescuemap {
namespace {

using testing::expect_knn_matches;
using testing::expect_nearest_matches;
using testing::expect_radius_matches;

std::vector<Point3f> every_nth(const std::vector<Point3f>& pts, std::size_t step) {
  std::vector<Point3f> out;
  for (std::size_t i = 0; i < pts.size(); i += step) out.push_back(pts[i]);
  return out;
}

void check_all_backends(const std::vector<Point3f>& model, const std::vector<Point3f>& queries, const std::string& what,
                        std::initializer_list<float> max_dists) {
  BruteForceIndex brute;
  brute.build(model);
  const auto few = every_nth(queries, std::max<std::size_t>(1, queries.size() / 120));
  std::vector<std::vector<Neighbor>> truth;
  for (const float md : max_dists) {
    truth.emplace_back(queries.size());
    for (std::size_t i = 0; i < queries.size(); ++i) truth.back()[i] = brute.nearest(queries[i], md);
  }
  for (const auto& name : nn_backend_names()) {
    if (name == "brute" || name == "flann-rand") continue;
    auto index = make_nn_index(name);
    index->build(model);
    std::size_t t = 0;
    for (const float md : max_dists) expect_nearest_matches(*index, truth[t++], queries, md, what);
    expect_knn_matches(*index, brute, few, 10, *max_dists.begin() * 2, what);
    expect_radius_matches(*index, brute, few, *max_dists.begin(), 0, what);
    expect_radius_matches(*index, brute, few, *max_dists.begin() * 2, 25, what);
  }
}

TEST(SearchRealData, ThreeDtkScan001AgainstScan000) {
  REQUIRE_DATA("3dtk_dat/scan001.3d");
  const auto dir = rescuemap::testing::data_dir() / "3dtk_dat";
  ReadOptions ro;
  ro.min_range = 0.48;
  ro.max_range = 30.0;
  const PointCloud model = read_cloud(dir / "scan000.3d", ro);
  PointCloud data = read_cloud(dir / "scan001.3d", ro);
  ASSERT_GT(model.size(), 70000U);
  const Transform T0 = read_pose(dir / "scan000.pose");
  const Transform T1 = read_pose(dir / "scan001.pose");
  transform_in_place(T0.inverse() * T1, data.points);
  check_all_backends(model.points, every_nth(data.points, 60), "3dtk_dat", {0.01F, 0.1F, 0.5F});
}

TEST(SearchRealData, Hannover1Subset) {
  REQUIRE_DATA("hannover1_scans000-065/scan010.asc");
  const auto dir = rescuemap::testing::data_dir() / "hannover1_scans000-065";
  const PointCloud model = read_cloud(dir / "scan010.asc");
  const PointCloud data = read_cloud(dir / "scan011.asc");
  check_all_backends(model.points, every_nth(data.points, 10), "hannover1", {0.1F, 1.0F});
}

TEST(SearchRealData, BunnyScans) {
  REQUIRE_DATA("stanford_bunny/bun045.ply");
  const auto dir = rescuemap::testing::data_dir() / "stanford_bunny";
  const PointCloud model = read_cloud(dir / "bun000.ply");
  const PointCloud data = read_cloud(dir / "bun045.ply");
  check_all_backends(model.points, every_nth(data.points, 20), "bunny", {0.001F, 0.005F});
}

}  // namespace
}  // namespace rescuemap
