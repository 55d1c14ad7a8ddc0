#pragma once
// The settings of one terrain run (`rescuemap terrain`, docs/terrain.md): the robot
// and its traversability rules, the elevation grid, the ground under each stop, the
// dynamic-point filter and the OctoMap. One root for the schema (terrain_schema.hpp)
// that the command's flags, `--set KEY=VALUE` and docs/config.md derive from; the
// defaults are the member structs' own.

#include "rescuemap/terrain/dynamic_points.hpp"
#include "rescuemap/terrain/elevation_map.hpp"
#include "rescuemap/terrain/traversability.hpp"

namespace rescuemap {

struct TerrainParams {
  TraversabilityParams traversability;  // robot.* (the robot profile) and traversability.*
  // elevation.*; its overhang_gap is replaced by robot.height (elevation_params_for), as
  // the live layer does: the surfaces a robot reaches are those it fits under.
  ElevationMapParams elevation;
  double stand_radius = 0.0;            // m, stand.radius: fill_stand_footprints, [0, 10]; 0 = off
  DynamicPointsParams dynamic;          // dynamic.*
  bool remove_dynamic = false;          // dynamic.enabled
  bool octomap = true;                  // octomap.enabled
  double octomap_resolution = 0.05;     // m, octomap.resolution, [0.005, 10]
  int pad = 4;                          // grid.pad: unknown cells around the map, [0, 100000]

  // The elevation parameters the grid is built with (overhang gap = robot height).
  ElevationMapParams elevation_for_robot() const { return elevation_params_for(traversability.robot, elevation); }
  // Every range (through the schema) and the members' cross-field rules; InvalidArgument
  // naming the key.
  void validate() const;
};

}  // namespace rescuemap
