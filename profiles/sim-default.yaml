# rescuemap simulator profile (rescuemap simulate --profile FILE). Every key is optional;
# omitted keys keep the built-in defaults (include/rescuemap/sim/simulation_schema.hpp;
# docs/config.md is the table). Metres, seconds, degrees where the key says _deg.

threads: 2                     # threads for the ray casting [1, 256]

arena:                         # the NIST-style arena (SYSTEM.md section 8)
  path_width: 1.2              # m, lane between blocks and outer walls [0.6, 5]
  block_length: 2.4            # m, each block along x [0.5, 20]
  block_width: 2.4             # m, blocks along y (= middle region width) [0.5, 20]
  stepfield_length: 1.2        # m, between the blocks [0.2, 10]
  wall_height: 1.2             # m, height of every wall [0.3, 5]
  wall_thickness: 0.05         # m, thickness of every wall [0.01, 0.5]
  ramp_deg: 15.0               # deg, slope of the sideways and ridge ramps [1, 35]
  ramp_length: 1.2             # m, one ramp panel along the lane [0.3, 5]
  steep_ramp_deg: 30.0         # deg, slope of the steep ridge [1, 45]
  stepfield_cell: 0.2          # m, post size of the stepfield [0.05, 1]
  stepfield_max_height: 0.3    # m, tallest stepfield post [0, 1]
  fiducial_size: 0.1           # m, fiducial cube edge [0.02, 0.5]
  sideways_ramps: true         # sideways ramps on the south side
  ridge_ramps: true            # north side: four ramps meeting pairwise
  steep_ramps: false           # a steep ridge on the east side
  stairs: false                # stairs instead of the stepfield, up to the east block's roof
  second_level: false          # railing and objects on the east block's roof
  pit_and_step: false          # west lane: a pit against the outer wall and a stair step across the lane
  pit_depth: 0.3               # m, depth of the pit [0.02, 2]
  stair_step_height: 0.1       # m, a platform the robot climbs up and down [0.01, 0.5]
  clutter_boxes: 24            # boxes against the walls, seeded [0, 1000]
  fiducials: 8                 # cubes on the walls, seeded [0, 1000]

scanner:                       # the 2D laser scanner (Hokuyo URG-04LX by default)
  fov_deg: 240.0               # deg, total field of view, centred on the scanner's x axis [1, 360]
  step_deg: 0.36               # deg, angular resolution [0.01, 10]
  range_min: 0.02              # m, shortest reading [0, 10]
  range_max: 5.6               # m, longest reading [0.001, 100]
  scan_rate_hz: 20.0           # Hz, 2D scans per second [0.1, 1000]
  mirror_fraction: 0.6666666666666666 # part of a mirror turn spent measuring the FOV [0, 1]
  noise_sigma_near: 0.01       # m, range noise sigma up to noise_near_limit [0, 1]
  noise_near_limit: 1.0        # m, end of the near noise zone [0, 100]
  noise_relative_far: 0.01     # sigma as a fraction of the range beyond noise_near_limit [0, 0.5]
  range_resolution: 0.001      # m, readings are quantised to this; 0 = off [0, 0.1]
  dropout_probability: 0.002   # chance that a beam with a target reports no return [0, 1]
  no_return: zero              # zero | above_max: what a beam without return reads: 0 (Hokuyo) or range_max + 1 m (SICK)
  noise: true                  # false: exact ranges, dropouts off too

tilt:                          # the tilt actuator that nods the scanner
  start_deg: -45.0             # deg, tilted back (scanner looking up) [-90, 90]
  end_deg: 45.0                # deg, tilted forward (looking down) [-90, 90]
  sweep_time_s: 9.0            # s, duration of the uniform sweep [0.05, 120]
  sample_rate_hz: 50.0         # Hz, angle readings per second [1, 1e4]
  angle_noise_deg: 0.05        # deg, sigma of each reading [0, 5]
  latency_s: 0.01              # s, reading stamped t is the angle at t - latency_s [0, 1]
  resolution_deg: 0.0          # deg, readings quantised to this (RX-10: 0.29); 0 = off [0, 5]
  noise: true                  # false: exact readings (latency still applies)

mount:                         # where the scanner sits on the robot
  tilt_in_robot:               # T_robot_tilt
    x: 0.15                    # m, offset along x [-2, 2]
    y: 0.0                     # m, offset along y [-2, 2]
    z: 0.4                     # m, offset along z [-2, 2]
    roll_deg: 0.0              # deg, rotation about x [-180, 180]
    pitch_deg: 0.0             # deg, rotation about y [-90, 90]
    yaw_deg: 0.0               # deg, rotation about z [-180, 180]
  scanner_in_tilt:             # T_tilt_scanner
    x: 0.02                    # m, offset along x [-2, 2]
    y: 0.0                     # m, offset along y [-2, 2]
    z: 0.05                    # m, offset along z [-2, 2]
    roll_deg: 0.0              # deg, rotation about x [-180, 180]
    pitch_deg: 0.0             # deg, rotation about y [-90, 90]
    yaw_deg: 0.0               # deg, rotation about z [-180, 180]

path:                          # the robot's drive through the arena
  stop_spacing_m: 1.0          # m, distance driven between stops [0.1, 10]
  laps: 1                      # laps of a long run: laps - 1 more loops before the final `loops`, revisiting every place [1, 50]
  loops: 1.15                  # how far to drive, in loops of the lane centre line [0, 20]
  lateral_jitter_m: 0.05       # m, sigma of the offset from the centre line [0, 0.2]
  yaw_jitter_deg: 3.0          # deg, sigma of the heading offset from the lane direction [0, 45]
  speed_mps: 0.3               # m/s, driving speed (for the stamps) [0.01, 10]
  settle_s: 1.0                # s, pause before each sweep [0, 60]
  footprint_half_length: 0.25  # m, wheel contact points for the ground pose [0.05, 1]
  footprint_half_width: 0.2    # m, wheel contact points for the ground pose [0.05, 1]

odometry:                      # the odometry and IMU error model
  enabled: true                # false: odometry = planar truth, IMU exact
  trans_bias: 0.02             # systematic distance over-read, fraction of distance [-0.5, 0.5]
  trans_noise: 0.03            # sigma, fraction of distance [0, 0.5]
  lateral_noise: 0.01          # m/m, sigma per m driven [0, 0.5]
  rot_noise: 0.03              # rad/rad, sigma per rad turned [0, 0.5]
  rot_noise_per_m_deg: 0.3     # deg/m, sigma per m driven [0, 20]
  heading_drift_deg_per_m: 0.6 # deg/m, systematic, per m driven [-20, 20]
  slip_probability: 0.03       # per step on flat floor [0, 1]
  slip_probability_rough: 0.4  # per step touching a rough zone [0, 1]
  slip_trans_m: 0.12           # m, largest extra distance of a slip event [0, 2]
  slip_yaw_deg: 4.0            # deg, largest heading error of a slip event [0, 45]
  imu_sigma_deg: 0.15          # deg, roll/pitch noise [0, 10]
