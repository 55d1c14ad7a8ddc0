#pragma once
// Traversability of an elevation grid for one robot (RobotProfile), after the
// geometric terrain assessment of Wermelinger, Fankhauser, Diethelm, Krüsi,
// Siegwart & Hutter, "Navigation planning for legged robots in challenging
// terrain", IROS 2016 (ETH's traversability_estimation): per cell three
// measures over the robot's footprint disc around it,
//   slope      the angle between z and the normal of the least-squares plane
//              z = a·x + b·y + d through the footprint's known cells,
//   step       the largest height difference between 8-neighbouring cells
//              anywhere in the footprint (a step the robot meets while its
//              centre is on this cell; on a ramp of angle α it is c·tan α only),
//   roughness  the RMS residual of the footprint's heights to that plane,
// each compared with its limit: above the limit the cell is blocked, above
// risky_fraction of it risky, else free. Cells that are unknown, or whose
// footprint has less than min_known_fraction of its cells known, are unknown;
// free cells with less than free_known_fraction known are risky (occluded drops).
// Unseen drops: an unknown cell u under a free-space ceiling (ElevationGrid::
// ceiling, the lowest beam that passed over it) lies at least h_k − ceiling(u)
// below a known cell k the robot could stand on (its own 8-neighbour step within
// the limit); over their distance L a slope within the limit explains at most
// (L − c)·tan(max_slope) of that, so the rest is a step no scan saw: a cell whose
// footprint holds both u and k (L within the footprint radius) takes it as its step (a pit's inside, the floor
// beside a ramp's top; after Heckman et al. 2007's occlusion labelling).
// The planner cost (Wermelinger eq. 1, as a cost instead of a traversability)
// is w_slope·slope/max_slope + w_step·step/max_step + w_rough·roughness/limit,
// clamped to [0, 1]; blocked cells cost 1, unknown cells NaN.

#include <cstddef>
#include <cstdint>
#include <vector>

#include "rescuemap/terrain/elevation_map.hpp"
#include "rescuemap/terrain/robot_profile.hpp"

namespace rescuemap {

enum class TerrainClass : std::uint8_t { kUnknown = 0, kFree = 1, kRisky = 2, kBlocked = 3 };
const char* terrain_class_name(TerrainClass c);  // "unknown", "free", "risky", "blocked"

struct TraversabilityParams {
  RobotProfile robot;
  double risky_fraction = 0.7;       // a measure above this share of its limit makes the cell risky, [0.05, 1]
  double min_known_fraction = 0.5;   // share of the footprint's cells that must be known, [0.05, 1]
  // A free cell whose footprint has less than this share known is risky instead:
  // unknown cells beside known ground are often occluded drops (a ramp's end,
  // a pit's far edge) that no step can be measured at, [0.05, 1]
  double free_known_fraction = 0.9;
  bool unseen_drops = true;          // steps into unknown cells from their ceilings (file comment)
  double roughness_limit = 0.0;      // m, RMS residual that blocks (0 = half the robot's ground clearance), [0, 2]
  double weight_slope = 0.4;         // cost weights, each [0, 1], sum > 0
  double weight_step = 0.4;
  double weight_roughness = 0.2;

  // Throws InvalidArgument naming the field and its allowed range (robot included).
  void validate() const;
  double effective_roughness_limit() const { return roughness_limit > 0.0 ? roughness_limit : 0.5 * robot.ground_clearance; }
};

// Per cell, same layout as the ElevationGrid it came from. Measures are NaN
// where the class is unknown.
struct TraversabilityGrid {
  double cell_size = 0.05;
  double x0 = 0.0, y0 = 0.0;
  int nx = 0, ny = 0;
  std::vector<TerrainClass> cls;
  std::vector<float> slope_deg;   // degrees
  std::vector<float> step;        // m (an unseen drop included: TraversabilityParams::unseen_drops)
  std::vector<float> roughness;   // m
  std::vector<float> cost;        // [0, 1], NaN unknown
  // Known cells made risky or blocked by an unseen drop (their step, above risky_fraction of
  // the limit, is one: TraversabilityParams::unseen_drops).
  std::size_t unseen_drop_cells = 0;

  std::size_t size() const { return cls.size(); }
  std::size_t index(int i, int j) const { return static_cast<std::size_t>(j) * static_cast<std::size_t>(nx) + static_cast<std::size_t>(i); }
};

struct ClassCounts {
  std::size_t unknown = 0, free = 0, risky = 0, blocked = 0;
  std::size_t known() const { return free + risky + blocked; }
};
ClassCounts count_classes(const TraversabilityGrid& grid);

// Throws InvalidArgument for invalid params or an inconsistent grid.
TraversabilityGrid compute_traversability(const ElevationGrid& grid, const TraversabilityParams& params);

// The elevation grid's settings for a robot: `base` with the overhang gap set to the
// robot's height, since a surface the robot fits under is not its ground (the
// terrain command and serve's live layer both build their grid with it).
ElevationMapParams elevation_params_for(const RobotProfile& robot, ElevationMapParams base = {});

}  // namespace rescuemap
