#pragma once
// What the terrain must allow for one robot (profiles/robot-*.yaml): the
// limits its traversability is judged against.

namespace rescuemap {

struct RobotProfile {
  double max_step_height = 0.12;   // m, highest step the robot climbs, [0.005, 2]
  double max_slope_deg = 25.0;     // degrees, steepest slope it drives, [1, 80]
  double footprint_radius = 0.30;  // m, radius of the disc the robot covers, [0.02, 5]
  double ground_clearance = 0.08;  // m, free height under the belly, [0.005, 2]
  double height = 0.50;            // m, free height the robot needs above the ground, [0.05, 5]

  // Throws InvalidArgument naming the field and its allowed range; also when
  // the ground clearance is not below the robot's height.
  void validate() const;
};

}  // namespace rescuemap
