#include <gtest/gtest.h>

#include <cmath>

#include "rescuemap/core/error.hpp"
#include "rescuemap/terrain/elevation_map.hpp"
#include "rescuemap/terrain/traversability.hpp"
#include "terrain/terrain_test_util.hpp"

using namespace rescuemap;
using rescuemap::testing::kPi;

namespace {

constexpr double kCell = 0.05;
constexpr int kN = 60;  // 3 m × 3 m

TraversabilityGrid assess(const std::function<double(double, double)>& f, const TraversabilityParams& tp = {}) {
  ElevationMap map;
  map.insert(rescuemap::testing::surface_points(kN, kCell, f));
  return compute_traversability(map.grid(), tp);
}

}  // namespace

// Ramps of 15°, 20° and 30° along x: the footprint's plane has exactly that
// slope, the local step is c·tan α, the residual is 0; the default robot
// (25° max, risky above 70 % = 17.5°) finds them free, risky and blocked.
TEST(Traversability, RampsHaveTheirExactSlope) {
  struct Case {
    double deg;
    TerrainClass expected;
  };
  for (const Case& cs : {Case{15.0, TerrainClass::kFree}, Case{20.0, TerrainClass::kRisky},
                         Case{30.0, TerrainClass::kBlocked}}) {
    const double t = std::tan(cs.deg * kPi / 180.0);
    const TraversabilityGrid g = assess([t](double x, double) { return t * x; });
    ASSERT_EQ(g.nx, kN);
    const std::size_t k = g.index(30, 30);
    EXPECT_NEAR(g.slope_deg[k], cs.deg, 1e-3) << cs.deg;
    EXPECT_NEAR(g.step[k], kCell * t, 1e-5) << cs.deg;
    EXPECT_NEAR(g.roughness[k], 0.0, 1e-5) << cs.deg;
    EXPECT_EQ(g.cls[k], cs.expected) << cs.deg;
  }
}

TEST(Traversability, DiagonalRampSlopeIsTheSteepestDescent) {
  // z = a·x + b·y: the slope is atan(√(a² + b²)), here atan(0.5) = 26.565°.
  const TraversabilityGrid g = assess([](double x, double y) { return 0.3 * x + 0.4 * y; });
  const std::size_t k = g.index(30, 30);
  EXPECT_NEAR(g.slope_deg[k], std::atan(0.5) * 180.0 / kPi, 1e-3);
  EXPECT_NEAR(g.step[k], kCell * 0.7, 1e-5);  // the diagonal neighbour
}

// A 10 cm step at x = 1.5 m: every cell whose footprint (radius 0.30 m = 6
// cells) reaches one of the two edge columns (i = 29, 30) sees exactly 10 cm.
TEST(Traversability, StepHeightWithinTheFootprint) {
  TraversabilityParams tp;
  tp.robot.max_step_height = 0.12;  // risky above 8.4 cm
  const TraversabilityGrid g = assess([](double x, double) { return x >= 1.5 ? 0.10 : 0.0; }, tp);
  for (int i = 0; i < kN; ++i) {
    const std::size_t k = g.index(i, 30);
    const bool sees = i >= 29 - 6 && i <= 30 + 6;
    EXPECT_NEAR(g.step[k], sees ? 0.10 : 0.0, 1e-6) << i;
    if (i >= 6 && i < kN - 6) {
      EXPECT_EQ(g.cls[k], sees ? TerrainClass::kRisky : TerrainClass::kFree) << i;
    }
  }
  // The same step blocks a robot that climbs 8 cm.
  tp.robot.max_step_height = 0.08;
  const TraversabilityGrid b = assess([](double x, double) { return x >= 1.5 ? 0.10 : 0.0; }, tp);
  EXPECT_EQ(b.cls[b.index(30, 30)], TerrainClass::kBlocked);
  EXPECT_EQ(b.cost[b.index(30, 30)], 1.0f);
  EXPECT_EQ(b.cls[b.index(10, 30)], TerrainClass::kFree);
  EXPECT_FLOAT_EQ(b.cost[b.index(10, 30)], 0.0f);
}

TEST(Traversability, CostGrowsWithSlopeAndStaysInZeroOne) {
  double last = -1.0;
  for (double deg : {0.0, 5.0, 10.0, 15.0, 20.0}) {
    const double t = std::tan(deg * kPi / 180.0);
    const TraversabilityGrid g = assess([t](double x, double) { return t * x; });
    const float cost = g.cost[g.index(30, 30)];
    EXPECT_GT(cost, last) << deg;
    EXPECT_LE(cost, 1.0f);
    last = cost;
  }
}

TEST(Traversability, RoughGroundIsRiskyOrBlocked) {
  // A checkerboard of ±2 cm: RMS residual 2 cm; the default limit is half the
  // 8 cm ground clearance = 4 cm (risky above 2.8 cm), so 2 cm is free, 5 cm blocked.
  auto board = [](double amp) {
    return [amp](double x, double y) {
      return ((static_cast<int>(std::floor(x / kCell)) + static_cast<int>(std::floor(y / kCell))) % 2 == 0) ? amp : -amp;
    };
  };
  TraversabilityParams tp;
  tp.robot.max_step_height = 0.3;  // steps are not what this test is about
  const TraversabilityGrid a = assess(board(0.02), tp);
  EXPECT_NEAR(a.roughness[a.index(30, 30)], 0.02, 1e-3);
  EXPECT_EQ(a.cls[a.index(30, 30)], TerrainClass::kFree);
  const TraversabilityGrid b = assess(board(0.05), tp);
  EXPECT_EQ(b.cls[b.index(30, 30)], TerrainClass::kBlocked);
}

TEST(Traversability, EmptyAndTinyMapsAreAllUnknown) {
  ElevationMap empty;
  const TraversabilityGrid e = compute_traversability(empty.grid(5), {});
  EXPECT_EQ(count_classes(e).known(), 0u);
  EXPECT_EQ(count_classes(e).unknown, e.size());
  // One point, and one line of points (a single scan line): footprints are
  // mostly unknown, so every cell is unknown, and nothing crashes on the
  // degenerate plane fit.
  ElevationMap one;
  one.insert(std::vector<Point3f>{{0.5f, 0.5f, 0.0f}});
  EXPECT_EQ(count_classes(compute_traversability(one.grid(10), {})).known(), 0u);
  ElevationMap line;
  std::vector<Point3f> pts;
  for (int i = 0; i < 100; ++i) pts.emplace_back(0.05f * i, 0.0f, 0.0f);
  line.insert(pts);
  EXPECT_EQ(count_classes(compute_traversability(line.grid(10), {})).known(), 0u);
}

TEST(Traversability, SparseFootprintIsUnknownDenseIsKnown) {
  // Only every other cell column known: 55 of the footprint's 113 cells at
  // best, below the default 0.5 share; with min_known_fraction 0.9 all unknown.
  ElevationMap map;
  std::vector<Point3f> pts;
  for (const Point3f& p : rescuemap::testing::surface_points(kN, kCell, [](double, double) { return 0.0; }))
    if (static_cast<int>(p.x() / kCell) % 2 == 0) pts.push_back(p);
  map.insert(pts);
  TraversabilityParams tp;
  tp.min_known_fraction = 0.9;
  EXPECT_EQ(count_classes(compute_traversability(map.grid(), tp)).known(), 0u);
  tp.min_known_fraction = 0.3;
  // Known, but with half the footprint unseen: risky (free_known_fraction 0.9), not free.
  const ClassCounts sparse = count_classes(compute_traversability(map.grid(), tp));
  EXPECT_EQ(sparse.free, 0u);
  EXPECT_GT(sparse.risky, 0u);
  tp.free_known_fraction = 0.3;
  EXPECT_GT(count_classes(compute_traversability(map.grid(), tp)).free, 0u);
}

TEST(Traversability, BadRobotProfilesAreRefusedWithTheAllowedRange) {
  struct Bad {
    void (*set)(RobotProfile&);
    const char* field;
    const char* range;
  };
  const Bad bad[] = {
      {[](RobotProfile& r) { r.max_step_height = -0.1; }, "robot.max_step_height", "[0.005, 2]"},
      {[](RobotProfile& r) { r.max_slope_deg = 95.0; }, "robot.max_slope_deg", "[1, 80]"},
      {[](RobotProfile& r) { r.footprint_radius = 0.0; }, "robot.footprint_radius", "[0.02, 5]"},
      {[](RobotProfile& r) { r.ground_clearance = std::nan(""); }, "robot.ground_clearance", "[0.005, 2]"},
      {[](RobotProfile& r) { r.height = 10.0; }, "robot.height", "[0.05, 5]"},
  };
  for (const Bad& b : bad) {
    TraversabilityParams tp;
    b.set(tp.robot);
    try {
      compute_traversability(ElevationGrid::unknown(0.05, 0, 0, 4, 4), tp);
      ADD_FAILURE() << b.field << " accepted";
    } catch (const InvalidArgument& e) {
      const std::string m = e.what();
      EXPECT_NE(m.find(b.field), std::string::npos) << m;
      EXPECT_NE(m.find(b.range), std::string::npos) << m;
    }
  }
  RobotProfile r;
  r.ground_clearance = 0.6;  // above its 0.5 m height
  EXPECT_THROW(r.validate(), InvalidArgument);
  TraversabilityParams tp;
  tp.weight_slope = tp.weight_step = tp.weight_roughness = 0.0;
  EXPECT_THROW(tp.validate(), InvalidArgument);
}
