#include "rescuemap/terrain/terrain_params.hpp"

#include "rescuemap/terrain/terrain_schema.hpp"

namespace rescuemap {

void TerrainParams::validate() const {
  config::check(terrain_schema(), *this);  // every key's range, in the keys a user writes
  traversability.validate();               // the robot's clearance below its height, the cost weights
  elevation_for_robot().validate();        // the grid's size in cells
  dynamic.validate();
}

}  // namespace rescuemap
