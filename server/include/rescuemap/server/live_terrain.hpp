#pragma once
// The live traversability layer of `serve` (GET /api/terrain, docs/api.md): the
// elevation map and traversability classes (terrain/, docs/terrain.md) of the
// map as it is now, for the viewer's terrain layer and for planners.
//
// Computed on demand on the HTTP thread that asks, never on the mapper's: while
// the poses stay (no loop closure since), only the scans that arrived since the
// last request are inserted (the grid update costs 12-20 ms per 120k-point scan);
// a pose correction rebuilds the elevation map from every accepted scan at its
// new pose. One answer is cached per map state (event seq), so many viewers cost
// one computation.

#include <cstdint>
#include <memory>
#include <mutex>
#include <optional>
#include <string>

#include <Eigen/Core>

#include "rescuemap/config/schema.hpp"
#include "rescuemap/server/live_map.hpp"
#include "rescuemap/terrain/elevation_map.hpp"
#include "rescuemap/terrain/traversability.hpp"

namespace rescuemap::server {

// The keys of a serve profile's terrain: section (live_terrain_schema(), docs/server.md) but
// the scanner's origin, which the serve command derives from the source (a flag).
struct LiveTerrainParams {
  // Cell size, ranges (terrain/elevation_map.hpp); its overhang_gap is replaced by the
  // robot's height (elevation_params_for), as the terrain command does.
  ElevationMapParams elevation;
  TraversabilityParams traversability;   // the robot and the class rules (terrain/traversability.hpp)
  Eigen::Vector3d sensor_in_scan = Eigen::Vector3d::Zero();  // m, the scanner's origin in the scan frame
  // m, the unseen ground within this of each accepted scan's origin is filled on the scan frame's
  // x-y plane (terrain/stand_footprint.hpp; for scan frames on the ground under the robot), [0, 10]; 0 = off
  double stand_radius = 0.0;
  void validate() const;  // the ranges through live_terrain_schema() ("terrain." keys), the cross-field rules
};

// robot.*, traversability.*, elevation.* (no overhang_gap: the robot's height) and
// stand.radius: the terrain command's keys (terrain/terrain_schema.hpp) that a live layer uses.
const config::Schema<LiveTerrainParams>& live_terrain_schema();

class LiveTerrain {
 public:
  LiveTerrain(const LiveMap& map, LiveTerrainParams params);  // validates
  // The JSON body of GET /api/terrain for the map's current state.
  std::string json();

 private:
  const LiveMap& map_;
  LiveTerrainParams params_;
  std::mutex mutex_;
  std::optional<ElevationMap> elevation_;
  std::uint64_t pose_version_ = 0;
  std::size_t inserted_ = 0;  // scans of the snapshot (by arrival) already in elevation_
  std::uint64_t cached_seq_ = 0;
  std::string cached_;
};

}  // namespace rescuemap::server
