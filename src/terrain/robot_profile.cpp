#include "rescuemap/terrain/robot_profile.hpp"

#include "rescuemap/core/error.hpp"
#include "rescuemap/terrain/terrain_schema.hpp"

namespace rescuemap {

void RobotProfile::validate() const {
  config::check(robot_profile_schema(), *this, "robot.");  // every range (terrain_schema.hpp)
  if (ground_clearance >= height)
    throw InvalidArgument("robot.ground_clearance must be below robot.height (the belly is under the top)");
}

}  // namespace rescuemap
