#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <string>

#include "common/temp_dir.hpp"
#include "rescuemap/core/error.hpp"
#include "rescuemap/terrain/occupancy_export.hpp"

using namespace rescuemap;

namespace {

// A wall at x = 2 m seen from the origin: a fan of points over y, z in [-0.5, 0.5].
std::vector<Point3f> wall_scan() {
  std::vector<Point3f> pts;
  for (int j = 0; j <= 20; ++j)
    for (int k = 0; k <= 20; ++k) pts.emplace_back(2.0f, -0.5f + 0.05f * j, -0.5f + 0.05f * k);
  return pts;
}

std::string head(const std::filesystem::path& p, std::size_t n) {
  std::ifstream in(p, std::ios::binary);
  std::string s(n, '\0');
  in.read(s.data(), static_cast<std::streamsize>(n));
  s.resize(static_cast<std::size_t>(in.gcount()));
  return s;
}

}  // namespace

TEST(OccupancyMap, RayCastingFreesTheBeamsAndOccupiesTheEnds) {
  OccupancyMap map;
  const auto pts = wall_scan();
  map.insert_scan(pts, Eigen::Vector3d(0.01, 0.01, 0.01));
  EXPECT_GT(map.occupancy({2.01, 0.01, 0.01}), 0.5);
  EXPECT_LT(map.occupancy({1.0, 0.01, 0.01}), 0.5);
  EXPECT_TRUE(std::isnan(map.occupancy({-3.0, 0.0, 0.0})));  // behind the sensor: never seen
  const OccupancySummary s = map.summary();
  EXPECT_EQ(s.scans, 1u);
  EXPECT_EQ(s.points, pts.size());
  EXPECT_GT(s.occupied_leaves, 100u);
  EXPECT_GT(s.free_leaves, s.occupied_leaves);
  EXPECT_GT(s.volume_free_m3, 0.1);
}

TEST(OccupancyMap, PointsWithoutOriginsAreOnlyOccupied) {
  OccupancyMap map;
  map.insert_points(wall_scan());
  const OccupancySummary s = map.summary();
  EXPECT_EQ(s.free_leaves, 0u);
  EXPECT_GT(s.occupied_leaves, 0u);
}

TEST(OccupancyMap, WritesBinaryAndFullFiles) {
  rescuemap::testing::TempDir dir("octomap");
  OccupancyMap map;
  map.insert_scan(wall_scan(), Eigen::Vector3d::Zero());
  map.write_binary(dir / "map.bt");
  map.write_full(dir / "map.ot");
  EXPECT_EQ(head(dir / "map.bt", 28), "# Octomap OcTree binary file");
  EXPECT_EQ(head(dir / "map.ot", 21), "# Octomap OcTree file");
  EXPECT_THROW(map.write_binary(dir / "no" / "such" / "dir" / "x.bt"), std::runtime_error);
}

TEST(OccupancyMap, BadParametersAreRefused) {
  OccupancyMapParams p;
  p.resolution = 0.0;
  EXPECT_THROW(OccupancyMap{p}, InvalidArgument);
  p = {};
  p.prob_hit = 0.4;
  EXPECT_THROW(OccupancyMap{p}, InvalidArgument);
  OccupancyMap m;
  EXPECT_THROW(m.insert_scan(wall_scan(), Eigen::Vector3d(std::nan(""), 0, 0)), InvalidArgument);
}
