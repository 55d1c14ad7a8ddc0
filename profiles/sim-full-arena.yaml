# The RoboCup Rescue extras on top of the thesis's layout: a 30° ridge on the east side,
# stairs (instead of the stepfield) up to a second level on the east block, more fiducials.
# rescuemap simulate --out DIR --profile profiles/sim-full-arena.yaml
arena:
  steep_ramps: true
  stairs: true
  second_level: true
  fiducials: 12
