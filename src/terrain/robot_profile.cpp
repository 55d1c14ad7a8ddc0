#include "rescuemap/terrain/robot_profile.hpp"

#include "rescuemap/core/error.hpp"

namespace rescuemap {

void RobotProfile::validate() const {
  require_in_range("robot.max_step_height", max_step_height, 0.005, 2.0);
  require_in_range("robot.max_slope_deg", max_slope_deg, 1.0, 80.0);
  require_in_range("robot.footprint_radius", footprint_radius, 0.02, 5.0);
  require_in_range("robot.ground_clearance", ground_clearance, 0.005, 2.0);
  require_in_range("robot.height", height, 0.05, 5.0);
  if (ground_clearance >= height)
    throw InvalidArgument("robot.ground_clearance must be below robot.height (the belly is under the top)");
}

}  // namespace rescuemap
