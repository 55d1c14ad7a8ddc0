# mapping3DPlayback: mapping from recorded raw logs: 2D laser scans, tilt actuator
# readings, odometry and IMU per stop, assembled into 3D scans here (as on the robot).
#   rescuemap serve --profile mapping3DPlayback --input run/raw.rmlog   (rescuemap simulate writes one)
# Without --input the simulated robot's raw data is assembled instead (simulation_raw).
profile: mapping3DPlayback
source:
  type: simulation_raw  # becomes raw_log when --input names a raw log
  pace: max
mapper:                 # the keys of a map profile (profiles/map-default.yaml, docs/config.md)
  strategy: metascan
  threads: 1
  voxel:
    size: 0.05          # m, voxel reduction before matching (0 = off): keeps a live run at the robot's pace
sinks:
  publish: true
  map: playback_map     # map.ply + trajectory.tum when the log is done
server:
  listen: 127.0.0.1
  port: 8080
