#include "rescuemap/server/live_terrain.hpp"

#include <cstring>
#include <vector>

#include <nlohmann/json.hpp>

#include "rescuemap/core/error.hpp"
#include "rescuemap/terrain/stand_footprint.hpp"
#include "rescuemap/terrain/terrain_schema.hpp"

namespace rescuemap::server {

const config::Schema<LiveTerrainParams>& live_terrain_schema() {
  using P = LiveTerrainParams;
  static const config::Schema<LiveTerrainParams> s = [] {
    config::Schema<LiveTerrainParams> x;
    add_grid_keys(x, &P::traversability, &P::elevation, &P::stand_radius);  // the terrain command's keys
    return x;
  }();
  return s;
}

void LiveTerrainParams::validate() const {
  config::check(live_terrain_schema(), *this, "terrain.");
  traversability.validate();                                             // the robot's belly under its top, weights
  elevation_params_for(traversability.robot, elevation).validate();      // the grid's size in cells
  if (!sensor_in_scan.allFinite()) throw InvalidArgument("terrain: sensor_in_scan must be finite");
}

LiveTerrain::LiveTerrain(const LiveMap& map, LiveTerrainParams params) : map_(map), params_(std::move(params)) {
  params_.validate();
  params_.elevation = elevation_params_for(params_.traversability.robot, params_.elevation);
}

std::string LiveTerrain::json() {
  const MapSnapshot snap = map_.snapshot();
  std::lock_guard lock(mutex_);
  if (!cached_.empty() && snap.seq == cached_seq_) return cached_;
  // A pose correction moves scans already in the grid: start again from every scan.
  if (!elevation_ || snap.pose_version != pose_version_ || snap.scans.size() < inserted_) {
    elevation_.emplace(params_.elevation);
    inserted_ = 0;
    pose_version_ = snap.pose_version;
  }
  std::vector<Point3f> pts;
  std::vector<Transform> stands;  // T_map_scan of the scans inserted now (stand_radius)
  for (std::size_t k = inserted_; k < snap.scans.size(); ++k) {
    const MapSnapshot::Scan& s = snap.scans[k];
    if (!s.accepted || !s.xyz || s.count == 0) continue;
    pts.resize(s.count);
    std::memcpy(pts.data(), s.xyz->data(), s.count * 3 * sizeof(float));  // little-endian float32 triplets
    const Eigen::Isometry3f T = s.pose.cast<float>();
    for (Point3f& p : pts) p = T * p;
    elevation_->insert(pts, s.pose * params_.sensor_in_scan);
    stands.push_back(s.pose);
  }
  inserted_ = snap.scans.size();
  // After the scans so far; a later scan replaces what it sees of the fill (insert_fill). The
  // earlier stops' discs are filled or seen already: only the new stops can add cells.
  fill_stand_footprints(*elevation_, stands, params_.stand_radius);
  const ElevationGrid grid = elevation_->grid();
  const TraversabilityGrid trav = compute_traversability(grid, params_.traversability);
  // One character per cell, row by row from (x0, y0): '0' unknown, '1' free, '2' risky,
  // '3' blocked (TerrainClass): as compact as raw bytes and readable as text.
  std::string classes(trav.size(), '0');
  for (std::size_t i = 0; i < trav.size(); ++i) classes[i] = static_cast<char>('0' + static_cast<int>(trav.cls[i]));
  const ClassCounts c = count_classes(trav);
  nlohmann::json j = {{"seq", snap.seq},
                      {"pose_version", snap.pose_version},
                      {"robot",
                       {{"max_step_height", params_.traversability.robot.max_step_height},
                        {"max_slope_deg", params_.traversability.robot.max_slope_deg},
                        {"footprint_radius", params_.traversability.robot.footprint_radius}}},
                      {"cell_size", grid.cell_size},
                      {"x0", grid.x0},
                      {"y0", grid.y0},
                      {"nx", grid.nx},
                      {"ny", grid.ny},
                      {"counts", {{"free", c.free}, {"risky", c.risky}, {"blocked", c.blocked}, {"unknown", c.unknown}}},
                      {"classes", std::move(classes)}};
  cached_ = j.dump();
  cached_seq_ = snap.seq;
  return cached_;
}

}  // namespace rescuemap::server
