# A larger tracked robot with flippers (RoboCup Rescue class): climbs 30° ramps and 20 cm steps.
robot:
  max_step_height: 0.20
  max_slope_deg: 35
  footprint_radius: 0.40
  ground_clearance: 0.12
  height: 0.70
