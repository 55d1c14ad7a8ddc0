# rescuemap simulator profile (rescuemap simulate --profile FILE). Every key is optional;
# omitted keys keep the built-in defaults. Metres, seconds, degrees where the key says _deg.
threads: 2
arena:
  path_width: 1.2
  block_length: 2.4
  block_width: 2.4
  stepfield_length: 1.2
  wall_height: 1.2
  wall_thickness: 0.05
  ramp_deg: 15
  ramp_length: 1.2
  steep_ramp_deg: 30
  stepfield_cell: 0.2
  stepfield_max_height: 0.3
  fiducial_size: 0.1
  sideways_ramps: true
  ridge_ramps: true
  steep_ramps: false
  stairs: false
  second_level: false
  clutter_boxes: 24
  fiducials: 8
scanner:
  fov_deg: 240
  step_deg: 0.36
  range_min: 0.02
  range_max: 5.6
  scan_rate_hz: 20
  mirror_fraction: 0.6666666666666666
  noise_sigma_near: 0.01
  noise_near_limit: 1
  noise_relative_far: 0.01
  range_resolution: 0.001
  dropout_probability: 0.002
  no_return: zero
  noise: true
tilt:
  start_deg: -45
  end_deg: 45
  sweep_time_s: 9
  sample_rate_hz: 50
  angle_noise_deg: 0.05
  latency_s: 0.01
  resolution_deg: 0
  noise: true
mount:
  tilt_in_robot:
    x: 0.15
    y: 0
    z: 0.4
    roll_deg: 0
    pitch_deg: 0
    yaw_deg: 0
  scanner_in_tilt:
    x: 0.02
    y: 0
    z: 0.05
    roll_deg: 0
    pitch_deg: 0
    yaw_deg: 0
path:
  stop_spacing_m: 1
  loops: 1.15
  lateral_jitter_m: 0.05
  yaw_jitter_deg: 3
  speed_mps: 0.3
  settle_s: 1
  footprint_half_length: 0.25
  footprint_half_width: 0.2
  laps: 1
odometry:
  enabled: true
  trans_bias: 0.02
  trans_noise: 0.03
  lateral_noise: 0.01
  rot_noise: 0.03
  rot_noise_per_m_deg: 0.3
  heading_drift_deg_per_m: 0.6
  slip_probability: 0.03
  slip_probability_rough: 0.4
  slip_trans_m: 0.12
  slip_yaw_deg: 4
  imu_sigma_deg: 0.15
