#include <cmath>
#include <string>

#include <gtest/gtest.h>

#include "common/schema_ranges.hpp"
#include "rescuemap/core/error.hpp"
#include "rescuemap/sim/arena.hpp"
#include "rescuemap/sim/simulation_schema.hpp"
#include "rescuemap/core/units.hpp"

using namespace rescuemap;

namespace {
}

TEST(Arena, DeterministicFromSeed) {
  const Arena a = build_arena(ArenaParams{}, 7), b = build_arena(ArenaParams{}, 7), c = build_arena(ArenaParams{}, 8);
  ASSERT_EQ(a.mesh.vertices.size(), b.mesh.vertices.size());
  for (std::size_t i = 0; i < a.mesh.vertices.size(); ++i) ASSERT_EQ(a.mesh.vertices[i], b.mesh.vertices[i]);
  bool differs = a.mesh.vertices.size() != c.mesh.vertices.size();
  for (std::size_t i = 0; !differs && i < a.mesh.vertices.size(); ++i) differs = a.mesh.vertices[i] != c.mesh.vertices[i];
  EXPECT_TRUE(differs);
}

TEST(Arena, ThesisLayoutGeometry) {
  const ArenaParams p;
  const Arena a = build_arena(p, 1);
  // Lane centre line: a rectangle 1.2 m inside... 7.2 m by 3.6 m.
  ASSERT_EQ(a.loop.size(), 4u);
  EXPECT_NEAR((a.loop[1] - a.loop[0]).norm(), p.middle_length() + p.path_width, 1e-12);
  EXPECT_NEAR((a.loop[2] - a.loop[1]).norm(), p.block_width + p.path_width, 1e-12);
  // Flat floor at a corner, the block roofs at wall height.
  EXPECT_NEAR(a.ground_height(-0.6, -0.6), 0.0, 1e-6);
  EXPECT_NEAR(a.ground_height(1.2, 1.2), p.wall_height, 1e-6);
  // North lane: ridge ramps reach ramp_length·tan(15°) at their top.
  const double ridge_top = p.ramp_length * std::tan(15 * kDeg);
  EXPECT_NEAR(a.ground_height(0.5 + p.ramp_length, p.block_width + 0.6), ridge_top, 1e-5);
  EXPECT_NEAR(a.ground_height(0.5 + 0.5 * p.ramp_length, p.block_width + 0.6), 0.5 * ridge_top, 1e-5);
  // South lane: sideways ramps slope 15° across the lane.
  const double h1 = a.ground_height(1.2, -0.9), h2 = a.ground_height(1.2, -0.3);
  EXPECT_NEAR(std::atan2(h2 - h1, 0.6), 15 * kDeg, 1e-5);
  // Stepfield posts between the blocks, up to 0.3 m.
  const double s = a.ground_height(p.block_length + 0.5, 1.1);
  EXPECT_GT(s, 0.05);
  EXPECT_LE(s, p.stepfield_max_height + 1e-6);
  EXPECT_TRUE(a.in_rough_zone({p.block_length + 0.5, 1.1}));
  EXPECT_FALSE(a.in_rough_zone({-0.6, -0.6}));
  EXPECT_EQ(a.fiducials.size(), 8u);
  int clutter = 0;
  for (Surface su : a.mesh.surface) clutter += su == Surface::kClutter;
  EXPECT_GT(clutter, 12 * 10);  // most of the 24 boxes (12 triangles each) found a free spot
}

TEST(Arena, OptionsAddSteepRampsStairsAndSecondLevel) {
  ArenaParams p;
  p.steep_ramps = true;
  p.stairs = true;
  p.second_level = true;
  const Arena a = build_arena(p, 1);
  const double x = p.middle_length() + 0.6;
  const double y_top = 0.5 * p.block_width;
  EXPECT_NEAR(a.ground_height(x, y_top - 0.3), 0.3 * std::tan(30 * kDeg), 1e-5);
  // Stairs: monotone steps up to the east block's roof.
  double last = -1;
  for (double xs = p.block_length + 0.05; xs < p.block_length + p.stepfield_length; xs += 0.15) {
    const double h = a.ground_height(xs, 1.2);
    EXPECT_GT(h, last);
    last = h;
  }
  EXPECT_NEAR(last, p.wall_height, 1e-5);
  int level2 = 0;
  for (Surface su : a.mesh.surface) level2 += su == Surface::kLevel2;
  EXPECT_GT(level2, 0);
}

TEST(Arena, ValidateRefusesOutOfRange) {
  ArenaParams p;
  p.path_width = 0.1;
  EXPECT_THROW(build_arena(p, 1), InvalidArgument);
  p = ArenaParams{};
  p.ramp_length = 3.0;  // four ridge ramps no longer fit beside the blocks
  EXPECT_THROW(build_arena(p, 1), InvalidArgument);
}

TEST(Arena, FiducialScoreCountsPointsOnTheFrontFace) {
  const Arena a = build_arena(ArenaParams{}, 2);
  ASSERT_FALSE(a.fiducials.empty());
  const Fiducial& f = a.fiducials[0];
  PointCloud map;
  for (int i = 0; i < 10; ++i) map.points.push_back((f.front_center + 0.003 * i * Eigen::Vector3d::UnitZ()).cast<float>());
  map.points.push_back((f.front_center + 0.2 * f.normal).cast<float>());  // in front of it, not on it
  const FiducialScore s = score_fiducials(a, map);
  EXPECT_EQ(s.points[0], 10u);
  EXPECT_EQ(s.seen, 1u);
  // The face point lies on the arena.
  EXPECT_LT(distance_to_arena(a, f.front_center.cast<float>()), 1e-5);
}

// The simulator's ranges are spelled once, in simulation_schema.hpp: validate() refuses
// a value beyond either end of every ranged key of the arena, path and odometry
// sections naming the key as a profile spells it; the cross-field rules stay.
TEST(SimParams, RangesComeFromTheSchema) {
  int checked = 0;
  rescuemap::testing::for_each_value_beyond_range(simulation_schema(), SimulationParams{},
                                       [&](const config::Field& f, const SimulationParams& p) {
                                         try {
                                           p.validate();
                                           ADD_FAILURE() << f.key << " accepted out of range";
                                         } catch (const InvalidArgument& e) {
                                           EXPECT_NE(std::string(e.what()).find(f.key + " = "), std::string::npos)
                                               << f.key << ": " << e.what();
                                           ++checked;
                                         }
                                       });
  EXPECT_GE(checked, 60);  // arena 16, path 9, odometry 11 keys, two ends each (less the unbounded ones)
  ArenaParams a;
  a.path_width = 0.1;
  try {
    a.validate();
    FAIL();
  } catch (const InvalidArgument& e) {
    EXPECT_NE(std::string(e.what()).find("arena.path_width = 0.1 is out of range [0.6, 5] (m)"), std::string::npos)
        << e.what();
  }
  a = ArenaParams{};
  a.pit_and_step = true;
  a.path_width = 0.8;  // in range, too narrow for the pit: the cross-field rule
  EXPECT_THROW(a.validate(), InvalidArgument);
  EXPECT_NO_THROW(SimulationParams{}.validate());
}
