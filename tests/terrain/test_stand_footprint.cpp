#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "rescuemap/core/error.hpp"
#include "rescuemap/terrain/elevation_map.hpp"
#include "rescuemap/terrain/stand_footprint.hpp"

using namespace rescuemap;

namespace {

// A floor at z = 0 on 2.5 cm spacing over [-2, 2]², except within `hole` of the
// origin (the ground a scanner on a robot standing there does not see).
std::vector<Point3f> floor_with_hole(double hole) {
  std::vector<Point3f> pts;
  for (int i = -80; i < 80; ++i)
    for (int j = -80; j < 80; ++j) {
      const double x = 0.0125 + 0.025 * i, y = 0.0125 + 0.025 * j;
      if (std::hypot(x, y) >= hole) pts.emplace_back(static_cast<float>(x), static_cast<float>(y), 0.0f);
    }
  return pts;
}

ElevationMapParams params() {
  ElevationMapParams p;
  p.cell_size = 0.05;
  return p;
}

double height_at(const ElevationMap& map, double x, double y) {
  const ElevationGrid g = map.grid(x - 0.025, y - 0.025, 1, 1);
  return g.known(0) ? g.height[0] : std::nan("");
}

}  // namespace

TEST(StandFootprint, FillsTheUnseenGroundUnderTheRobotOnItsBasePlane) {
  ElevationMap map(params());
  map.insert(floor_with_hole(0.6));
  EXPECT_TRUE(std::isnan(height_at(map, 0.0, 0.0)));
  const std::vector<Transform> stand{Transform::Identity()};
  const std::size_t filled = fill_stand_footprints(map, stand, 0.3);
  // The cells of the 0.3 m disc: about π · 0.3² / 0.05² = 113.
  EXPECT_GT(filled, 100u);
  EXPECT_LT(filled, 130u);
  EXPECT_NEAR(height_at(map, 0.0, 0.0), 0.0, 1e-6);
  EXPECT_NEAR(height_at(map, 0.2, -0.1), 0.0, 1e-6);
  EXPECT_TRUE(std::isnan(height_at(map, 0.45, 0.0)));  // beyond the radius: still unknown
  EXPECT_EQ(fill_stand_footprints(map, stand, 0.3), 0u);  // nothing left to fill
}

TEST(StandFootprint, ATiltedRobotFillsItsPlaneAndSeenCellsAreKept) {
  ElevationMap map(params());
  // A box top 0.2 m high at (0.1, 0) under the robot's disc, seen by a scan.
  std::vector<Point3f> box;
  for (int k = 0; k < 6; ++k) box.emplace_back(0.11f + 0.005f * k, 0.01f, 0.2f);
  map.insert(box);
  // The robot pitched up 15° (nose up: ground in front higher), standing at (0, 0, 0).
  Transform T = Transform::Identity();
  T.linear() = Eigen::AngleAxisd(-15.0 * M_PI / 180.0, Eigen::Vector3d::UnitY()).toRotationMatrix();
  const std::vector<Transform> stand{T};
  fill_stand_footprints(map, stand, 0.3);
  // A filled cell's points lie on the base plane: z = x · tan 15° (cell centre x = -0.175).
  EXPECT_NEAR(height_at(map, -0.175, 0.125), -0.175 * std::tan(15.0 * M_PI / 180.0), 0.01);
  EXPECT_NEAR(height_at(map, 0.125, 0.025), 0.2, 1e-3);  // the seen box keeps its height
}

TEST(StandFootprint, ZeroRadiusDoesNothingAndBadRadiiAreRefused) {
  ElevationMap map(params());
  const std::vector<Transform> stand{Transform::Identity()};
  EXPECT_EQ(fill_stand_footprints(map, stand, 0.0), 0u);
  EXPECT_EQ(map.cells(), 0u);
  EXPECT_THROW(fill_stand_footprints(map, stand, -0.1), InvalidArgument);
  EXPECT_THROW(fill_stand_footprints(map, stand, 11.0), InvalidArgument);
  EXPECT_THROW(fill_stand_footprints(map, stand, std::nan("")), InvalidArgument);
}

// Filled between scans (serve's live layer) or after them (the command): a scan that sees a
// filled cell later replaces the fill there, so both end with the same map.
TEST(StandFootprint, AScanInsertedAfterTheFillReplacesItWhereItSees) {
  const std::vector<Transform> stand{Transform::Identity()};
  // The second scan sees a box top 0.1 m high at (0.1, 0), inside the stop's disc.
  std::vector<Point3f> box;
  for (int k = 0; k < 6; ++k) box.emplace_back(0.11f + 0.005f * k, 0.01f, 0.1f);
  ElevationMap live(params()), batch(params());
  live.insert(floor_with_hole(0.6));
  fill_stand_footprints(live, stand, 0.3);
  EXPECT_NEAR(height_at(live, 0.125, 0.025), 0.0, 1e-6);  // filled on the base plane
  live.insert(box);
  batch.insert(floor_with_hole(0.6));
  batch.insert(box);
  fill_stand_footprints(batch, stand, 0.3);
  EXPECT_NEAR(height_at(live, 0.125, 0.025), 0.1, 1e-3);  // the scan's box, not the fill under it
  const ElevationGrid a = live.grid(), b = batch.grid();
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t k = 0; k < a.size(); ++k) {
    ASSERT_EQ(a.count[k], b.count[k]) << k;
    if (a.known(k)) {
      ASSERT_EQ(a.height[k], b.height[k]) << k;
    }
  }
  EXPECT_EQ(fill_stand_footprints(live, stand, 0.3), 0u);  // called again: nothing new
}
