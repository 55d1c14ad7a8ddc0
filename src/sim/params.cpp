#include "rescuemap/core/error.hpp"
#include "rescuemap/sim/odometry_model.hpp"
#include "rescuemap/sim/simulation_params.hpp"
#include "rescuemap/sim/simulation_schema.hpp"

namespace rescuemap {

// The ranges are the schema's (simulation_schema.hpp), named as a simulator profile spells them.
void OdometryNoiseParams::validate() const { config::check(odometry_noise_schema(), *this, "odometry."); }

void PathParams::validate() const { config::check(path_schema(), *this, "path."); }

void SimulationParams::validate() const {
  arena.validate();   // its ranges and cross-field rules
  sensor.validate();  // the sensor layer's own ranges (scanner, tilt, mount)
  path.validate();
  odometry.validate();
  config::check(simulation_schema(), *this);  // threads (and the sections above once more)
}

}  // namespace rescuemap
