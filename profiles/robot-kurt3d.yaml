# A Kurt3D-class tracked rescue robot (the thesis's platform class): judged by
# `rescuemap terrain --robot profiles/robot-kurt3d.yaml`. Metres and degrees.
robot:
  max_step_height: 0.12   # highest step it climbs
  max_slope_deg: 25       # steepest slope it drives
  footprint_radius: 0.30  # disc the robot covers
  ground_clearance: 0.08  # free height under the belly
  height: 0.50            # free height it needs above the ground (overhangs above this are passable)
