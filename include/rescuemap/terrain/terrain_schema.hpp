#pragma once
// The schemas of the terrain layer's parameter structs (rescuemap/config/schema.hpp):
// RobotProfile (a robot profile's keys, profiles/robot-*.yaml), ElevationMapParams,
// TraversabilityParams (robot.* and traversability.*), DynamicPointsParams and the
// terrain command's root, TerrainParams. Their validate() check these ranges through
// them, and `rescuemap terrain` binds its flags and `--set KEY=VALUE` to them, so a
// range or a default is spelled once for profiles, flags, checks and docs/config.md.

#include "rescuemap/config/schema.hpp"
#include "rescuemap/terrain/terrain_params.hpp"

namespace rescuemap {

inline const config::Schema<RobotProfile>& robot_profile_schema() {
  using config::Range;
  using P = RobotProfile;
  static const config::Schema<RobotProfile> s = [] {
    config::Schema<RobotProfile> x;
    x.num("max_step_height", &P::max_step_height, "m", Range::closed(0.005, 2), "highest step the robot climbs")
        .num("max_slope_deg", &P::max_slope_deg, "deg", Range::closed(1, 80), "steepest slope it drives")
        .num("footprint_radius", &P::footprint_radius, "m", Range::closed(0.02, 5), "radius of the disc the robot covers")
        .num("ground_clearance", &P::ground_clearance, "m", Range::closed(0.005, 2),
             "free height under the belly (below robot.height); half of it is the default roughness limit")
        .num("height", &P::height, "m", Range::closed(0.05, 5),
             "free height the robot needs above the ground; overhangs higher than this are passable, and the "
             "terrain command's elevation grid separates surfaces by it (elevation_params_for)");
    return x;
  }();
  return s;
}

namespace detail {
// The terrain root leaves out overhang_gap: there it is robot.height (elevation_params_for),
// and a key that is set but not used would be a silent fallback.
inline config::Schema<ElevationMapParams> build_elevation_map_schema(bool with_overhang_gap) {
  using config::Range;
  using P = ElevationMapParams;
  config::Schema<ElevationMapParams> x;
  x.num("cell_size", &P::cell_size, "m", Range::closed(0.005, 10), "side of a grid cell");
  if (with_overhang_gap)
    x.num("overhang_gap", &P::overhang_gap, "m", Range::closed(0.02, 20),
          "empty height that separates two surfaces in a cell (the robot's height)");
  x.num("surface_band", &P::surface_band, "m", Range::closed(0, 5),
          "thickness of the top layer whose mean is a cell's height")
      .num("min_range", &P::min_range, "m", Range::closed(0, 1000), "points nearer their sensor origin are ignored")
      .num("max_range", &P::max_range, "m", Range::closed(0, 1e5).or_special(0, "no limit"),
          "points farther from their sensor origin are ignored")
      .num("max_above_sensor", &P::max_above_sensor, "m", Range::closed(0, 1000).or_special(0, "no limit"),
          "points higher above their sensor origin are ignored")
      .integer("min_top_points", &P::min_top_points, "", Range::closed(1, 1000),
          "a layer (top or bottom) needs this many points to be a surface")
      .num("min_layer_share", &P::min_layer_share, "", Range::closed(0, 1),
          "... and this share of its patch's points, once the patch has 4 x min_top_points")
      .num("leak_ratio", &P::leak_ratio, "", Range::closed(1, 1000),
          "a neighbour with this many times the points above its floor holds the face whose range-noise tail "
          "fell here")
      .num("surface_min_incidence_deg", &P::surface_min_incidence_deg, "deg", Range::closed(0, 90),
          "a return counts towards its cell's surface only when its beam came down at least this steeply")
      .num("ceiling_walk", &P::ceiling_walk, "m", Range::closed(0, 100).or_special(0, "off"),
          "the last this much (horizontally) of every downward beam bounds the height of the cells it passes "
          "over: free-space ceilings, from which unseen drops are found (Heckman et al. 2007)")
      .num("ceiling_margin", &P::ceiling_margin, "m", Range::closed(0, 10),
          "the part of a beam before its return that is not carved (range noise)")
      .integer("max_patches", &P::max_patches, "", Range::closed(1, 4),
          "surfaces kept per cell (the two nearest merge beyond)")
      .num("max_extent", &P::max_extent, "m", Range::closed(1, 1e6), "|x|, |y| beyond this are refused");
  return x;
}
}  // namespace detail

inline const config::Schema<ElevationMapParams>& elevation_map_schema() {
  static const config::Schema<ElevationMapParams> s = detail::build_elevation_map_schema(true);
  return s;
}

// robot.* (the RobotProfile) and traversability.* (the rest): the keys of the
// terrain root, where a robot profile's `robot:` section lands as it is.
inline const config::Schema<TraversabilityParams>& traversability_schema() {
  using config::Range;
  using P = TraversabilityParams;
  static const config::Schema<TraversabilityParams> s = [] {
    config::Schema<TraversabilityParams> x;
    x.nest("robot.", &P::robot, robot_profile_schema(),
           "the robot judged (a robot profile, profiles/robot-*.yaml, is this section alone)");
    x.section("traversability", "the classes and the planner cost (Wermelinger et al. 2016)")
        .num("traversability.risky_fraction", &P::risky_fraction, "", Range::closed(0.05, 1),
             "a measure above this share of its limit makes the cell risky")
        .num("traversability.min_known_fraction", &P::min_known_fraction, "", Range::closed(0.05, 1),
             "share of the footprint's cells that must be known, else the cell is unknown")
        .num("traversability.free_known_fraction", &P::free_known_fraction, "", Range::closed(0.05, 1),
             "a free cell whose footprint is known on less than this share is risky (unknown ground beside "
             "known ground may be an occluded drop)")
        .boolean("traversability.unseen_drops", &P::unseen_drops,
                 "steps into unknown cells from their free-space ceilings (elevation.ceiling_walk)")
        .num("traversability.roughness_limit", &P::roughness_limit, "m", Range::closed(0, 2).or_special(0, "half the robot's ground clearance"),
             "RMS residual to the footprint's plane that blocks")
        .num("traversability.weight_slope", &P::weight_slope, "", Range::closed(0, 1), "planner cost weight of the slope")
        .num("traversability.weight_step", &P::weight_step, "", Range::closed(0, 1), "planner cost weight of the step")
        .num("traversability.weight_roughness", &P::weight_roughness, "", Range::closed(0, 1),
             "planner cost weight of the roughness (the three must not all be 0)");
    return x;
  }();
  return s;
}

inline const config::Schema<DynamicPointsParams>& dynamic_points_schema() {
  using config::Range;
  using P = DynamicPointsParams;
  static const config::Schema<DynamicPointsParams> s = [] {
    config::Schema<DynamicPointsParams> x;
    x.num("voxel_size", &P::voxel_size, "m", Range::closed(0.01, 10), "the grid in which beams meet points")
        .num("disc_radius", &P::disc_radius, "m", Range::closed(0.005, 10),
             "the largest disc a point stands for (else its sample spacing)")
        .num("behind_margin", &P::behind_margin, "m", Range::closed(0, 100),
             "a beam counts only if it starts in front of and ends behind the point's plane by this (above range "
             "noise and registration error)")
        .num("min_incidence_deg", &P::min_incidence_deg, "deg", Range::closed(1, 90), "flatter crossings do not count")
        .integer("min_scans", &P::min_scans, "", Range::closed(1, 100000),
                 "a point is dynamic when the beams of this many other scans cross it")
        .num("max_beam_length", &P::max_beam_length, "m", Range::closed(0.1, 10000),
             "a beam is walked this far from its origin (its end still decides what is behind a plane)")
        .integer("normal_k", &P::normal_k, "", Range::closed(3, 1000), "neighbours for a point's normal (its own scan)")
        .num("normal_max_dist", &P::normal_max_dist, "m", Range::closed(1e-3, 100),
             "neighbours farther away are ignored for the normal")
        .num("min_planarity", &P::min_planarity, "", Range::closed(0, 1),
             "a neighbourhood is a plane when its middle principal variance is at least this share of the largest")
        .num("max_flatness", &P::max_flatness, "", Range::closed(0, 1),
             "... and its smallest at most this share of the middle")
        .integer("threads", &P::threads, "", Range::closed(1, 1024), "threads of the filter (the result does not depend on it)");
    return x;
  }();
  return s;
}

// The keys every terrain root shares (the command's TerrainParams, serve's live layer):
// robot.*, traversability.*, elevation.* (no overhang_gap: robot.height) and stand.radius.
template <class T>
void add_grid_keys(config::Schema<T>& x, TraversabilityParams T::*traversability, ElevationMapParams T::*elevation,
                   double T::*stand_radius) {
  x.nest("", traversability, traversability_schema());
  x.nest("elevation.", elevation, detail::build_elevation_map_schema(false),
         "the 2.5D elevation grid (Fankhauser et al. 2014; Triebel et al. 2006); two surfaces in a cell are "
         "separated by robot.height");
  x.section("stand", "the ground under each stop, where no scan saw it")
      .num("stand.radius", stand_radius, "m", config::Range::closed(0, 10).or_special(0, "off"),
           "the unseen ground within this of each scan's origin is filled on the scan frame's x-y plane (the "
           "robot stood there; for scan frames on the ground under the robot: the simulator's, hannover1's)");
}

inline const config::Schema<TerrainParams>& terrain_schema() {
  using config::Range;
  using P = TerrainParams;
  static const config::Schema<TerrainParams> s = [] {
    config::Schema<TerrainParams> x;
    add_grid_keys(x, &P::traversability, &P::elevation, &P::stand_radius);
    x.nest("dynamic.", &P::dynamic, dynamic_points_schema(),
           "the dynamic-point filter (points that the beams of other scans pass through: people, cars)");
    x.boolean("dynamic.enabled", &P::remove_dynamic,
              "drop the dynamic points before the grids are built (needs scan origins: a scan directory or a dump)");
    x.section("octomap", "the OctoMap of the occupancy (Hornung et al. 2013)")
        .boolean("octomap.enabled", &P::octomap, "write occupancy.bt / .ot (most of the time on large runs)")
        .num("octomap.resolution", &P::octomap_resolution, "m", Range::closed(0.005, 10), "leaf size");
    x.section("grid", "the written grids")
        .integer("grid.pad", &P::pad, "cells", Range::closed(0, 100000), "unknown cells around the map");
    return x;
  }();
  return s;
}

}  // namespace rescuemap
