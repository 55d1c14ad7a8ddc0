#include <gtest/gtest.h>

#include <cmath>

#include "rescuemap/core/error.hpp"
#include "rescuemap/terrain/elevation_map.hpp"
#include "terrain/terrain_test_util.hpp"

using namespace rescuemap;

namespace {

std::vector<Point3f> column(double x, double y, std::initializer_list<double> zs) {
  std::vector<Point3f> p;
  for (double z : zs) p.emplace_back(static_cast<float>(x), static_cast<float>(y), static_cast<float>(z));
  return p;
}

}  // namespace

TEST(ElevationMap, CellStatisticsAreExact) {
  ElevationMap map;
  const auto pts = column(0.12, 0.33, {0.01, 0.02, 0.03, 0.02});
  const InsertStats st = map.insert(pts);
  EXPECT_EQ(st.inserted, 4u);
  const ElevationGrid g = map.grid();
  ASSERT_EQ(g.nx, 1);
  ASSERT_EQ(g.ny, 1);
  EXPECT_DOUBLE_EQ(g.x0, 0.10);
  EXPECT_NEAR(g.y0, 0.30, 1e-12);
  EXPECT_EQ(g.count[0], 4u);
  EXPECT_NEAR(g.min[0], 0.01, 1e-7);
  EXPECT_NEAR(g.max[0], 0.03, 1e-7);
  EXPECT_NEAR(g.mean[0], 0.02, 1e-7);
  EXPECT_NEAR(g.variance[0], 0.0002 / 3.0, 1e-9);  // sample variance of 1, 2, 3, 2 cm
  EXPECT_NEAR(g.height[0], 0.02, 1e-7);            // all within the 4 cm surface band
}

TEST(ElevationMap, HeightIsTheTopLayerNotTheFaceOfAStep) {
  // A cell on the edge of a 20 cm step: floor points, face points, top points.
  // The top layer is the points within 4 cm of the highest one.
  ElevationMap map;
  map.insert(column(0.02, 0.02, {0.20, 0.21, 0.0, 0.0, 0.05, 0.10, 0.15, 0.19, 0.20}));
  const ElevationGrid g = map.grid();
  EXPECT_NEAR(g.height[0], (0.19 + 0.20 + 0.20 + 0.21) / 4.0, 1e-6);
  EXPECT_NEAR(g.min[0], 0.0, 1e-7);
  EXPECT_NEAR(g.max[0], 0.21, 1e-7);
  // Face points arriving bottom-up, each less than the band above the last:
  // points that fall out of the band as the top rises stay in it, so the
  // height errs low, by less than the band (the documented approximation).
  ElevationMap rising;
  rising.insert(column(0.02, 0.02, {0.0, 0.0, 0.05, 0.10, 0.15, 0.19, 0.20, 0.20, 0.21}));
  const double h = rising.grid().height[0];
  EXPECT_LT(h, 0.20);
  EXPECT_GT(h, 0.21 - 0.04);
}

TEST(ElevationMap, OverhangAboveTheGapKeepsTheFloor) {
  ElevationMapParams p;
  p.overhang_gap = 0.5;
  ElevationMap map(p);
  // A table top at 0.75 m over floor at 0 (order: table first, as a scan might see it).
  map.insert(column(0.02, 0.02, {0.75, 0.76, 0.0, 0.01}));
  // A shelf at 0.3 m: the robot does not fit under it, so it is the surface.
  map.insert(column(0.07, 0.02, {0.0, 0.30, 0.31}));
  const ElevationGrid g = map.grid();
  ASSERT_EQ(g.nx, 2);
  EXPECT_NEAR(g.height[0], 0.005, 1e-6);
  EXPECT_EQ(g.levels[0], 2);
  EXPECT_EQ(g.count[0], 2u);
  EXPECT_NEAR(g.height[1], 0.305, 1e-6);
  EXPECT_EQ(g.levels[1], 1);
  // A point that bridges the gap merges the patches.
  map.insert(column(0.02, 0.02, {0.4}));
  EXPECT_EQ(map.cell_at(0.02, 0.02)->used, 1);
  EXPECT_NEAR(map.grid().height[0], 0.755, 1e-6);
}

TEST(ElevationMap, MorePatchesThanAllowedMergeTheNearestTwo) {
  ElevationMapParams p;
  p.overhang_gap = 0.1;
  p.max_patches = 2;
  ElevationMap map(p);
  map.insert(column(0.02, 0.02, {0.0, 1.0, 1.5}));  // 1.5 is nearest 1.0: they merge
  const ElevationCell* c = map.cell_at(0.02, 0.02);
  ASSERT_NE(c, nullptr);
  ASSERT_EQ(c->used, 2);
  EXPECT_FLOAT_EQ(c->patches[0].hi, 0.0f);
  EXPECT_FLOAT_EQ(c->patches[1].lo, 1.0f);
  EXPECT_FLOAT_EQ(c->patches[1].hi, 1.5f);
  EXPECT_EQ(c->patches[1].count, 2u);
  map.insert(column(0.02, 0.02, {3.0}));  // now 0–1.0 is the smallest gap: the lower two merge
  ASSERT_EQ(c->used, 2);
  EXPECT_FLOAT_EQ(c->patches[0].lo, 0.0f);
  EXPECT_FLOAT_EQ(c->patches[0].hi, 1.5f);
  EXPECT_EQ(c->patches[0].count, 3u);
  EXPECT_FLOAT_EQ(c->patches[1].lo, 3.0f);
}

TEST(ElevationMap, SensorOriginLimitsRangeAndHeight) {
  ElevationMapParams p;
  p.min_range = 0.5;
  p.max_range = 5.0;
  p.max_above_sensor = 1.0;
  ElevationMap map(p);
  const std::vector<Point3f> pts = {{0.1f, 0.0f, 0.4f},   // too near
                                    {8.0f, 0.0f, 0.0f},   // too far
                                    {2.0f, 0.0f, 2.0f},   // 1.5 m above the sensor
                                    {2.0f, 0.0f, 0.0f},   // kept
                                    {std::nanf(""), 0.0f, 0.0f}};
  const InsertStats st = map.insert(pts, Eigen::Vector3d(0, 0, 0.5));
  EXPECT_EQ(st.inserted, 1u);
  EXPECT_EQ(st.skipped, 4u);
  EXPECT_EQ(map.cells(), 1u);
}

TEST(ElevationMap, ScanByScanEqualsAllAtOnce) {
  const auto pts = rescuemap::testing::surface_points(40, 0.05, [](double x, double y) { return 0.1 * x - 0.05 * y; });
  ElevationMap whole, parts;
  whole.insert(pts);
  const std::size_t half = pts.size() / 2;
  parts.insert(std::span(pts).first(half), Eigen::Vector3d(0, 0, 1));
  parts.insert(std::span(pts).subspan(half), Eigen::Vector3d(1, 1, 1));
  const ElevationGrid a = whole.grid(), b = parts.grid();
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t k = 0; k < a.size(); ++k) {
    EXPECT_EQ(a.count[k], b.count[k]);
    EXPECT_EQ(a.height[k], b.height[k]);
  }
}

TEST(ElevationMap, EmptyMapIsOneUnknownCell) {
  ElevationMap map;
  map.insert(std::vector<Point3f>{});
  const ElevationGrid g = map.grid(3);
  EXPECT_EQ(g.size(), 1u);
  EXPECT_EQ(g.known_cells(), 0u);
  EXPECT_TRUE(std::isnan(g.height[0]));
}

TEST(ElevationMap, PaddedAndWindowedGrids) {
  ElevationMap map;
  map.insert(column(1.01, 2.01, {0.3}));
  const ElevationGrid g = map.grid(2);
  EXPECT_EQ(g.nx, 5);
  EXPECT_EQ(g.ny, 5);
  EXPECT_EQ(g.known_cells(), 1u);
  EXPECT_EQ(g.count[g.index(2, 2)], 1u);
  const ElevationGrid w = map.grid(0.0, 0.0, 40, 60);
  EXPECT_EQ(w.count[w.index(20, 40)], 1u);
  EXPECT_EQ(w.known_cells(), 1u);
}

TEST(ElevationMap, ParametersOutOfRangeAreRefusedWithTheRange) {
  ElevationMapParams p;
  p.cell_size = 0.0;
  try {
    ElevationMap m(p);
    FAIL() << "cell_size 0 accepted";
  } catch (const InvalidArgument& e) {
    EXPECT_NE(std::string(e.what()).find("elevation.cell_size"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("[0.005, 10]"), std::string::npos) << e.what();
  }
  p = {};
  p.max_patches = 5;
  EXPECT_THROW(ElevationMap{p}, InvalidArgument);
  // Points beyond the extent are skipped, not turned into huge grids.
  ElevationMap m;
  EXPECT_EQ(m.insert(std::vector<Point3f>{{1e7f, 0.0f, 0.0f}}).skipped, 1u);
  EXPECT_EQ(m.cells(), 0u);
}

TEST(ElevationMap, AFewStrayPointsAboveManyDoNotMakeTheHeight) {
  // 40 floor points within 1 mm and two stray returns chained up a face to
  // 0.45 m: fewer than min_top_points (3) in the top layer of a 42-point patch,
  // so the height is the floor under them (the bottom layer: the points within
  // the 4 cm band of the lowest), not the stray top and not the patch mean.
  ElevationMap map;
  std::vector<Point3f> pts;
  double floor_sum = 0.0;
  for (int k = 0; k < 40; ++k) {
    pts.emplace_back(0.02f, 0.02f, 0.0001f * static_cast<float>(k % 10));
    floor_sum += static_cast<double>(pts.back().z());
  }
  pts.emplace_back(0.02f, 0.02f, 0.25f);
  pts.emplace_back(0.02f, 0.02f, 0.45f);
  map.insert(pts);
  const ElevationGrid g = map.grid();
  EXPECT_NEAR(g.max[0], 0.45, 1e-6);
  EXPECT_NEAR(g.height[0], floor_sum / 40.0, 1e-6);
  EXPECT_GT(g.mean[0], 0.01);  // the mean would have been pulled up by 1.7 cm
  // Three points up there are a surface (the top of a post seen from afar) when
  // the top layer holds its share (min_layer_share 0.25 of the patch): 3 of 5.
  ElevationMap post;
  post.insert(column(0.02, 0.02, {0.0, 0.0, 0.44, 0.45, 0.46}));
  EXPECT_NEAR(post.grid().height[0], (0.44 + 0.45 + 0.46) / 3.0, 1e-6);
}

namespace {

// A wall face on the west edge of cell (0, 0): floor points at z_floor, then
// `elevated` points strewn up the face (0.2, 0.3, ... m, rising, each starting a
// new top layer) ending in a top layer of three points at 1.05, 1.07, 1.09 m.
std::vector<Point3f> floor_and_face(double x, double y, int floor_points, double z_floor, int elevated) {
  std::vector<Point3f> p;
  for (int k = 0; k < floor_points; ++k) p.emplace_back(static_cast<float>(x), static_cast<float>(y), static_cast<float>(z_floor));
  for (int k = 0; k < elevated - 3; ++k)
    p.emplace_back(static_cast<float>(x), static_cast<float>(y), static_cast<float>(0.2 + 0.8 * k / std::max(1, elevated - 4)));
  for (double z : {1.05, 1.07, 1.09}) p.emplace_back(static_cast<float>(x), static_cast<float>(y), static_cast<float>(z));
  return p;
}

}  // namespace

TEST(ElevationMap, ATailOfAFaceNextDoorLeavesTheFloor) {
  // Cell (1, 0): 20 floor points at 1 cm and 12 points strewn above (a top layer of
  // 3 of 32 < 25 %, a floor layer of 20 of 32). Cell (0, 0) beside it: the face,
  // with 40 points above its floor: more than leak_ratio (3) times 12, so the
  // points in cell (1, 0) are the face's tail: its height is its floor.
  ElevationMap map;
  map.insert(floor_and_face(0.07, 0.02, 20, 0.01, 12));
  map.insert(floor_and_face(0.02, 0.02, 10, 0.0, 40));
  ElevationGrid g = map.grid();
  ASSERT_EQ(g.nx, 2);
  EXPECT_NEAR(g.height[1], 0.01, 1e-6);
  // The face cell: 10 of 50 on its floor (< 25 %), 3 in its top: neither layer
  // holds a share, the points stand up a face: an obstacle as high as its top.
  EXPECT_NEAR(g.height[0], 1.07, 1e-6);
  // Alone, cell (1, 0) holds the face itself (nothing next door holds more): its top.
  ElevationMap alone;
  alone.insert(floor_and_face(0.07, 0.02, 20, 0.01, 12));
  EXPECT_NEAR(alone.grid().height[0], 1.07, 1e-6);
  // A face on the edge between two cells leaves both about equal: both keep the top.
  ElevationMap edge;
  edge.insert(floor_and_face(0.07, 0.02, 20, 0.01, 12));
  edge.insert(floor_and_face(0.02, 0.02, 20, 0.01, 14));
  g = edge.grid();
  EXPECT_NEAR(g.height[0], 1.07, 1e-6);
  EXPECT_NEAR(g.height[1], 1.07, 1e-6);
  // With leak_ratio 1 the neighbour with at least as many raised points holds the
  // face: the cell with 14 keeps its top, the one with 12 is floor.
  ElevationMapParams p;
  p.leak_ratio = 1.0;
  ElevationMap eager(p);
  eager.insert(floor_and_face(0.07, 0.02, 20, 0.01, 12));
  eager.insert(floor_and_face(0.02, 0.02, 20, 0.01, 14));
  g = eager.grid();
  EXPECT_NEAR(g.height[0], 1.07, 1e-6);
  EXPECT_NEAR(g.height[1], 0.01, 1e-6);
}

TEST(ElevationMap, BottomLayerFollowsTheLowestPointsAndMerges) {
  // Points within the band of the lowest form the bottom layer; a new lowest more
  // than the band below starts it again (as the top layer does upwards).
  ElevationMap map;
  map.insert(column(0.02, 0.02, {0.30, 0.31, 0.10, 0.11, 0.12, 0.30}));
  const ElevationCell* c = map.cell_at(0.02, 0.02);
  ASSERT_NE(c, nullptr);
  EXPECT_EQ(c->ground().base_count, 3u);
  EXPECT_NEAR(c->ground().base_height(), 0.11, 1e-6);
  // Two patches (gap 0.1) merged by a bridging point: the lower patch's bottom layer stays.
  ElevationMapParams p;
  p.overhang_gap = 0.1;
  ElevationMap two(p);
  two.insert(column(0.02, 0.02, {0.5, 0.51, 0.0, 0.01, 0.02}));
  ASSERT_EQ(two.cell_at(0.02, 0.02)->used, 2);
  two.insert(column(0.02, 0.02, {0.1, 0.2, 0.3, 0.4}));
  const ElevationCell* m = two.cell_at(0.02, 0.02);
  ASSERT_EQ(m->used, 1);
  EXPECT_EQ(m->ground().base_count, 3u);
  EXPECT_NEAR(m->ground().base_height(), 0.01, 1e-6);
}

TEST(ElevationMap, LayerRuleParametersAreRefusedOutOfRange) {
  ElevationMapParams p;
  p.min_layer_share = 1.5;
  EXPECT_THROW(ElevationMap{p}, InvalidArgument);
  p = {};
  p.leak_ratio = 0.5;
  try {
    ElevationMap m(p);
    FAIL() << "leak_ratio 0.5 accepted";
  } catch (const InvalidArgument& e) {
    EXPECT_NE(std::string(e.what()).find("elevation.leak_ratio"), std::string::npos) << e.what();
  }
}
