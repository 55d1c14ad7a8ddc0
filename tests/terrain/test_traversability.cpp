#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <functional>
#include <vector>

#include <Eigen/Core>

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

namespace {

// A scan of a height field z = f(x, y) from `origin` by ray marching (5 mm steps, up
// to 6 m): azimuths ±40° about +x every 0.5°, elevations −3° … −70° every 0.25°; a beam
// returns where it first meets the surface (on a face it runs into, at the face's x).
std::vector<Point3f> scan_height_field(const Eigen::Vector3d& origin, const std::function<double(double, double)>& f) {
  std::vector<Point3f> pts;
  for (double az = -40.0; az <= 40.0 + 1e-9; az += 0.5)
    for (double el = -3.0; el >= -70.0 - 1e-9; el -= 0.25) {
      const double a = az * kPi / 180.0, e = el * kPi / 180.0;
      const Eigen::Vector3d d(std::cos(e) * std::cos(a), std::cos(e) * std::sin(a), std::sin(e));
      for (double s = 0.0; s < 6.0; s += 0.005) {
        const Eigen::Vector3d p = origin + s * d;
        if (p.z() <= f(p.x(), p.y())) {
          pts.push_back(p.cast<float>());
          break;
        }
      }
    }
  return pts;
}

struct Scanned {
  ElevationGrid grid;
  TraversabilityGrid with, without;
};

Scanned scan_and_assess(const std::function<double(double, double)>& f, const std::vector<Eigen::Vector3d>& origins) {
  ElevationMap map;
  for (const Eigen::Vector3d& o : origins) map.insert(scan_height_field(o, f), o);
  Scanned s;
  s.grid = map.grid(0.0, -1.0, 80, 40);  // x 0 … 4 m, y −1 … 1 m
  TraversabilityParams tp;
  s.with = compute_traversability(s.grid, tp);
  tp.unseen_drops = false;
  s.without = compute_traversability(s.grid, tp);
  return s;
}

}  // namespace

// A hole 0.3 m wide and 1 m deep across the floor at x = 2.0 … 2.3, scanned from 1 m
// up at x = 0.5 and x = 1.5: no beam reaches its floor or near wall, but the beams to
// its far wall pass through it below the floor (0.5 m past the edge, 1 m lower).
// Its cells are unknown. The floor 0.175 m before it is risky without their
// ceilings (its footprint is only 85 % known) and blocked with them: its footprint
// holds the edge and hole cells bounded 0.25 m below it, 0.1 m further on, more than
// the 0.12 m step and a 25° slope over 0.1 m allow. The floor 0.3 m before the hole,
// whose footprint ends at the edge, stays free.
TEST(Traversability, AnUnseenHoleIsADropFromTheBeamsThatPassedThroughIt) {
  auto hole = [](double x, double) { return x >= 2.0 && x < 2.3 ? -1.0 : 0.0; };
  const Scanned s = scan_and_assess(hole, {Eigen::Vector3d(0.5, 0.0, 1.0), Eigen::Vector3d(1.5, 0.0, 1.0)});
  const std::size_t inside = s.grid.index(42, 20), before = s.grid.index(36, 20), away = s.grid.index(33, 20);
  ASSERT_EQ(s.grid.count[inside], 0u) << "the hole's inside is unseen";
  ASSERT_LT(s.grid.ceiling[inside], -0.2f) << "beams passed through it below the floor";
  ASSERT_GT(s.grid.count[before], 0u);
  ASSERT_GT(s.grid.count[away], 0u);
  EXPECT_EQ(s.without.cls[before], TerrainClass::kRisky);
  EXPECT_EQ(s.with.cls[before], TerrainClass::kBlocked);
  EXPECT_GT(s.with.step[before], 0.12f);
  EXPECT_EQ(s.with.cls[away], TerrainClass::kFree);
  EXPECT_EQ(s.without.cls[away], TerrainClass::kFree);
  EXPECT_GT(s.with.unseen_drop_cells, 0u);
  EXPECT_EQ(s.without.unseen_drop_cells, 0u);
}

// Flat floor, and a crest with a 15° downslope (0.1 m down, then flat) that a scanner
// 0.3 m up and 2 m before it only grazes: its beams over the crest (8.5°) pass above
// the hidden slope and the floor below it and bound those unseen cells, but a slope
// within the robot's 25° explains what they leave open, so nothing is a drop and every
// class is the same with and without the ceilings.
TEST(Traversability, HiddenGroundThatASlopeCanExplainIsNoDrop) {
  const double t15 = std::tan(15.0 * kPi / 180.0);
  for (const auto& f : std::vector<std::function<double(double, double)>>{
           [](double, double) { return 0.0; },
           [t15](double x, double) { return x < 2.0 ? 0.0 : -std::min(0.1, (x - 2.0) * t15); }}) {
    const Scanned s = scan_and_assess(f, {Eigen::Vector3d(0.0, 0.0, 0.3)});
    EXPECT_EQ(s.with.unseen_drop_cells, 0u);
    EXPECT_EQ(s.with.cls, s.without.cls);
  }
  const Scanned crest = scan_and_assess([t15](double x, double) { return x < 2.0 ? 0.0 : -std::min(0.1, (x - 2.0) * t15); },
                                        {Eigen::Vector3d(0.0, 0.0, 0.3)});
  std::size_t bounded_unseen = 0;
  for (std::size_t k = 0; k < crest.grid.size(); ++k)
    bounded_unseen += crest.grid.count[k] == 0 && std::isfinite(crest.grid.ceiling[k]);
  EXPECT_GT(bounded_unseen, 10u) << "the test needs unseen cells under ceilings";
}

// The terrain command and serve's live layer build their grids with the robot's height as
// the overhang gap: a table top 0.6 m over the floor is an overhang the 0.5 m robot
// passes under (the floor stays the ground) and the ground itself for a 0.7 m robot.
TEST(Traversability, TheElevationGridOfARobotSeparatesOverhangsAtItsHeight) {
  ElevationMapParams base;
  base.cell_size = 0.1;
  RobotProfile small, tall;
  tall.height = 0.7;
  const ElevationMapParams ps = elevation_params_for(small, base), pt = elevation_params_for(tall, base);
  EXPECT_DOUBLE_EQ(ps.overhang_gap, 0.5);
  EXPECT_DOUBLE_EQ(pt.overhang_gap, 0.7);
  EXPECT_DOUBLE_EQ(pt.cell_size, 0.1);  // the rest is the base's
  std::vector<Point3f> column;
  for (int k = 0; k < 5; ++k) {
    column.emplace_back(0.05f, 0.05f, 0.0f);  // floor
    column.emplace_back(0.05f, 0.05f, 0.6f);  // table top
  }
  ElevationMap under(ps), blocked(pt);
  under.insert(column);
  blocked.insert(column);
  EXPECT_NEAR(under.grid().height[0], 0.0, 1e-6);
  EXPECT_EQ(under.grid().levels[0], 2);
  EXPECT_NEAR(blocked.grid().height[0], 0.6, 1e-6);
  EXPECT_EQ(blocked.grid().levels[0], 1);
}
