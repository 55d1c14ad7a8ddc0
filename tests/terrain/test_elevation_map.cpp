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
  // Face points arriving bottom-up, each less than the band above the last: the
  // points that fall out of the band as the top rises leave the top layer (it slides
  // with the top, EdgeLayer), so the height is the same as in any other order.
  ElevationMap rising;
  rising.insert(column(0.02, 0.02, {0.0, 0.0, 0.05, 0.10, 0.15, 0.19, 0.20, 0.20, 0.21}));
  EXPECT_NEAR(rising.grid().height[0], (0.19 + 0.20 + 0.20 + 0.21) / 4.0, 1e-6);
  // A whole face scanned bottom-up, 2 mm apart: its top layer is its top 4-5 cm, not
  // the face (an incremental sum of the points near the top kept all of them: 0.6 m).
  std::vector<Point3f> face;
  for (int k = 0; k <= 600; ++k) face.emplace_back(0.02f, 0.02f, 0.002f * static_cast<float>(k));
  ElevationMap up;
  up.insert(face);
  EXPECT_NEAR(up.grid().height[0], 1.2 - 0.0225, 0.003);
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
// new top layer) ending in a top layer of three points at 1.055, 1.07, 1.085 m.
std::vector<Point3f> floor_and_face(double x, double y, int floor_points, double z_floor, int elevated) {
  std::vector<Point3f> p;
  for (int k = 0; k < floor_points; ++k) p.emplace_back(static_cast<float>(x), static_cast<float>(y), static_cast<float>(z_floor));
  for (int k = 0; k < elevated - 3; ++k)
    p.emplace_back(static_cast<float>(x), static_cast<float>(y), static_cast<float>(0.2 + 0.8 * k / std::max(1, elevated - 4)));
  for (double z : {1.055, 1.07, 1.085}) p.emplace_back(static_cast<float>(x), static_cast<float>(y), static_cast<float>(z));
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
  EXPECT_EQ(c->ground().base_count(), 3u);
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
  EXPECT_EQ(m->ground().base_count(), 3u);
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

TEST(HeightHistogram, BinsEqualBruteForceAddedOrMergedInAnyOrder) {
  // Heights over 0-1.7 m added one at a time: the bins must hold exactly the points a
  // brute-force binning at the final width and offset puts there, and two histograms
  // of halves, merged, the same as one of all (the lattice makes merging exact).
  const double base = 0.01;
  std::vector<float> zs;
  std::uint64_t s = 12345;
  for (int k = 0; k < 500; ++k) {
    s = s * 6364136223846793005ULL + 1442695040888963407ULL;
    zs.push_back(static_cast<float>(-0.2 + 1.9 * static_cast<double>(s >> 11) / 9007199254740992.0));
  }
  HeightHistogram all, lo, hi;
  for (std::size_t k = 0; k < zs.size(); ++k) {
    all.add(zs[k], base);
    (k % 2 == 0 ? lo : hi).add(zs[k], base);
  }
  const double w = all.width(base);
  EXPECT_GE(w * HeightHistogram::kBins, 1.9 - w);  // the span fits
  std::array<std::uint32_t, HeightHistogram::kBins> brute{};
  for (float z : zs) {
    const auto j = static_cast<std::int64_t>(std::floor(z / w)) - all.offset;
    ASSERT_GE(j, 0);
    ASSERT_LT(j, HeightHistogram::kBins);
    ++brute[static_cast<std::size_t>(j)];
  }
  EXPECT_EQ(all.count, brute);
  EXPECT_EQ(all.total, 500u);
  lo.merge(hi);
  EXPECT_EQ(lo.level, all.level);
  EXPECT_EQ(lo.offset, all.offset);
  EXPECT_EQ(lo.count, all.count);
  for (int i = 0; i < HeightHistogram::kBins; ++i) EXPECT_NEAR(lo.sum[i], all.sum[i], 1e-3);
  // A narrow patch stays at the finest bins.
  HeightHistogram flat;
  for (float z : {0.001f, 0.004f, 0.012f, -0.003f}) flat.add(z, base);
  EXPECT_EQ(flat.level, 0);
}

TEST(HeightHistogram, DensestPeakIsASurfaceNotAFacePlateau) {
  const double base = 0.01, band = 0.04;
  // A floor of 30 points under a sparse tail: the floor is the densest window and a peak.
  HeightHistogram floor_tail;
  for (int k = 0; k < 30; ++k) floor_tail.add(0.002f * static_cast<float>(k % 5), base);
  for (int k = 0; k < 10; ++k) floor_tail.add(0.1f + 0.08f * static_cast<float>(k), base);
  const HeightHistogram::Layer f = floor_tail.densest(band, base, 2.0);
  EXPECT_GE(f.count, 30u);
  EXPECT_NEAR(f.mean, 0.004, 0.01);
  // A face: points evenly up 0.3-1.1 m, a little denser at 0.45 m (the sensor's height):
  // the densest window, but no peak.
  HeightHistogram face;
  for (int k = 0; k < 400; ++k) face.add(0.3f + 0.8f * static_cast<float>(k) / 400.0f, base);
  for (int k = 0; k < 30; ++k) face.add(0.44f + 0.001f * static_cast<float>(k % 10), base);
  EXPECT_NEAR(face.densest(band, base).mean, 0.45, 0.08);
  EXPECT_EQ(face.densest(band, base, 2.0).count, 0u);
}

namespace {

// A wall cell: `n` points evenly from the floor to 1.2 m.
std::vector<Point3f> wall(double x, double y, int n) {
  std::vector<Point3f> p;
  for (int k = 0; k < n; ++k)
    p.emplace_back(static_cast<float>(x), static_cast<float>(y), static_cast<float>(1.2 * k / (n - 1)));
  return p;
}

}  // namespace

TEST(ElevationMap, ABoxTopAgainstAWallIsNotTheWallsTail) {
  // Cell (1, 0): a box top at 0.21 m (40 points) whose floor is hidden (3 points of
  // noise at 0.02 m from its face) under 30 points of the wall's tail up to 0.9 m; the
  // wall next door, cell (0, 0), holds 300 points. The bottom layer is 3 of 73 points,
  // the top layer 1-2: the old rule read the tail's top, 0.9 m. The box top is the
  // patch's densest peak, and the wall next door holds the face: its height is 0.21 m.
  ElevationMap map;
  std::vector<Point3f> cell;
  for (int k = 0; k < 3; ++k) cell.emplace_back(0.07f, 0.02f, 0.02f);
  for (int k = 0; k < 40; ++k) cell.emplace_back(0.07f, 0.02f, 0.205f + 0.0025f * static_cast<float>(k % 5));
  for (int k = 0; k < 30; ++k) cell.emplace_back(0.07f, 0.02f, 0.3f + 0.02f * static_cast<float>(k));
  map.insert(cell);
  map.insert(wall(0.02, 0.02, 300));
  const ElevationGrid g = map.grid();
  ASSERT_EQ(g.nx, 2);
  EXPECT_NEAR(g.height[1], 0.21, 0.005);
  EXPECT_NEAR(g.height[0], 1.2, 0.04);  // the wall keeps its top
}

TEST(ElevationMap, AWallsDenseBandAtSensorHeightKeepsItsTop) {
  // A face whose lower part is hidden: 400 points from 0.3 to 1.1 m with 60 more in a
  // band at 0.45 m (the scanner's near-horizontal beams), one point in its top layer.
  // The band is the densest layer but no peak: the face is an obstacle as high as its top.
  ElevationMap map;
  std::vector<Point3f> p;
  for (int k = 0; k < 400; ++k) p.emplace_back(0.02f, 0.02f, 0.3f + 0.8f * static_cast<float>(k) / 399.0f);
  for (int k = 0; k < 60; ++k) p.emplace_back(0.02f, 0.02f, 0.43f + 0.0005f * static_cast<float>(k));
  map.insert(p);
  EXPECT_GT(map.grid().height[0], 1.05);
}

TEST(ElevationMap, FewPointsWithAStrayTopKeepTheirFloor) {
  // 8 floor points and 2 stray returns at 1 m in a cell too small for the share rule
  // (fewer than 4 · min_top_points): the floor is the layer, not the strays.
  ElevationMap map;
  map.insert(column(0.02, 0.02, {-0.008, 0.001, 0.0005, -0.002, 0.003, 0.001, 0.002, 0.0, 1.0, 1.0006}));
  EXPECT_NEAR(map.grid().height[0], 0.0, 0.005);
}

TEST(ElevationMap, OnlyAFacesTailIsUnknownButABoxEdgeIsKept) {
  // Cell (1, 0) holds two points at 0.5 and 0.65 m, no layer of min_top_points, all
  // above the floor of the wall next door, which holds 300: the wall's range-noise
  // tail. Nothing of this cell's ground was seen: unknown, not a 0.65 m obstacle.
  ElevationMap map;
  map.insert(column(0.07, 0.02, {0.5, 0.65}));
  map.insert(wall(0.02, 0.02, 300));
  ElevationGrid g = map.grid();
  ASSERT_EQ(g.nx, 2);
  EXPECT_FALSE(g.known(1));
  EXPECT_TRUE(std::isnan(g.height[1]));
  EXPECT_TRUE(g.known(0));
  // The same two points beside a box top at 0.62-0.66 m (cell (1, 1), 10 points) are
  // the sparse edge of that box: kept, as high as their top.
  ElevationMap boxed;
  boxed.insert(column(0.07, 0.02, {0.5, 0.65}));
  boxed.insert(wall(0.02, 0.02, 300));
  boxed.insert(column(0.07, 0.07, {0.62, 0.63, 0.64, 0.64, 0.65, 0.65, 0.66, 0.66, 0.64, 0.63}));
  g = boxed.grid();
  ASSERT_EQ(g.nx, 2);
  EXPECT_TRUE(g.known(g.index(1, 0)));
  EXPECT_NEAR(g.height[g.index(1, 0)], 0.65, 1e-6);
}

TEST(ElevationMap, NearHorizontalBeamsAreNoSurface) {
  // A wall at x = 0.02 m seen from 2 m away by a sensor 0.45 m up: 20 points spread
  // 0.3-1.1 m and a dense band of 200 at the sensor's height (its near-horizontal
  // beams), one point in the top layer. Without the sensor origin the band is a peak
  // holding most of the points and reads as a surface under a stray top; with it, the
  // band's beams came in within surface_min_incidence_deg (2°) of horizontal, no
  // horizontal surface can have returned them, and the face keeps its top.
  std::vector<Point3f> p;
  for (int k = 0; k < 20; ++k) p.emplace_back(0.02f, 0.02f, 0.3f + 0.8f * static_cast<float>(k) / 19.0f);
  for (int k = 0; k < 200; ++k) p.emplace_back(0.02f, 0.02f, 0.445f + 0.0001f * static_cast<float>(k % 100));
  ElevationMap no_origin;
  no_origin.insert(p);
  EXPECT_NEAR(no_origin.grid().height[0], 0.45, 0.01);
  ElevationMap seen;
  seen.insert(p, Eigen::Vector3d(2.0, 0.02, 0.45));
  EXPECT_GT(seen.grid().height[0], 1.05);
  ElevationMapParams bad;
  bad.surface_min_incidence_deg = 91.0;
  EXPECT_THROW(ElevationMap{bad}, InvalidArgument);
}

// One beam from (0, y, 1) down to (2, y, 0) along a row of cell centres: its last
// ceiling_walk metres (horizontal) up to ceiling_margin before the return bound the
// cells under it by the beam's height in the middle of its track over each.
TEST(ElevationMap, ABeamSetsTheCeilingOfTheCellsItPassesOver) {
  ElevationMapParams p;
  p.ceiling_walk = 1.0;
  p.ceiling_margin = 0.1;
  ElevationMap map(p);
  const double y = 0.025;
  const std::vector<Point3f> ret = {Point3f(2.0f, static_cast<float>(y), 0.0f)};
  map.insert(ret, Eigen::Vector3d(0.0, y, 1.0));
  auto beam_z = [](double x) { return 1.0 - x / 2.0; };
  EXPECT_TRUE(std::isnan(map.ceiling_at(0.975, y)));  // before the walk (2 − 1 m)
  EXPECT_NEAR(map.ceiling_at(1.025, y), beam_z(1.025), 1e-6);
  EXPECT_NEAR(map.ceiling_at(1.525, y), beam_z(1.525), 1e-6);
  const double x_end = 2.0 * (1.0 - 0.1 / std::sqrt(5.0));  // the margin before the return
  EXPECT_NEAR(map.ceiling_at(1.91, y), beam_z(0.5 * (1.9 + x_end)), 1e-6);
  EXPECT_TRUE(std::isnan(map.ceiling_at(1.975, y)));  // the return's own cell: within the margin
  EXPECT_TRUE(std::isnan(map.ceiling_at(1.525, y + 0.05)));  // beside the beam
  // A second, lower beam over the same cells lowers them; a higher one does not raise them.
  map.insert(std::vector<Point3f>{Point3f(2.0f, static_cast<float>(y), -0.5f)}, Eigen::Vector3d(0.0, y, 1.0));
  EXPECT_NEAR(map.ceiling_at(1.525, y), 1.0 - 1.5 * 1.525 / 2.0, 1e-6);
  map.insert(std::vector<Point3f>{Point3f(2.0f, static_cast<float>(y), 0.5f)}, Eigen::Vector3d(0.0, y, 1.0));
  EXPECT_NEAR(map.ceiling_at(1.525, y), 1.0 - 1.5 * 1.525 / 2.0, 1e-6);
  // In the grid, for the unknown cells under the beam too.
  const ElevationGrid g = map.grid(0.0, 0.0, 50, 1);
  EXPECT_NEAR(g.ceiling[g.index(30, 0)], 1.0 - 1.5 * 1.525 / 2.0, 1e-6);
  EXPECT_EQ(g.count[g.index(30, 0)], 0u);
  EXPECT_TRUE(std::isnan(g.ceiling[g.index(10, 0)]));
}

TEST(ElevationMap, NoCeilingsWithoutAnOriginOrWhenOff) {
  const std::vector<Point3f> ret = {Point3f(2.0f, 0.025f, 0.0f)};
  ElevationMap no_origin;
  no_origin.insert(ret);
  EXPECT_TRUE(std::isnan(no_origin.ceiling_at(1.5, 0.025)));
  ElevationMapParams p;
  p.ceiling_walk = 0.0;
  ElevationMap off(p);
  off.insert(ret, Eigen::Vector3d(0.0, 0.025, 1.0));
  EXPECT_TRUE(std::isnan(off.ceiling_at(1.5, 0.025)));
  // Upward beams (a ceiling return) bound nothing: the ground lies below them anyway.
  ElevationMap up;
  up.insert(std::vector<Point3f>{Point3f(2.0f, 0.025f, 2.0f)}, Eigen::Vector3d(0.0, 0.025, 1.0));
  EXPECT_TRUE(std::isnan(up.ceiling_at(1.5, 0.025)));
  p.ceiling_walk = -1.0;
  EXPECT_THROW(p.validate(), InvalidArgument);
}
