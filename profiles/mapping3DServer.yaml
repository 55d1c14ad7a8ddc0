# mapping3DServer (thesis appendix A, SYSTEM.md §7): mapping on the robot, the
# 3D map served to browsers on the team's laptops; no local display.
#   rescuemap serve --profile mapping3DServer            (the simulated arena, real pace)
#   rescuemap serve --profile mapping3DServer --input D  (a dump, a raw log or a scan directory)
profile: mapping3DServer
source:
  type: simulation      # simulation | simulation_raw | raw_log | dump | directory
  pace: real            # real (9 s per scan, like the robot) | max | speed-up factor N
  seed: 1
  max_scans: 0          # 0 = the whole run
mapper:                 # the keys of a map profile (profiles/map-default.yaml, docs/config.md)
  strategy: metascan    # odometry | pairwise | pairwise-iterated | metascan
  threads: 1
  voxel:
    size: 0.05          # m, voxel reduction before matching (0 = off): keeps a live run at the robot's pace
sinks:
  publish: true         # live map publisher (HTTP + Server-Sent Events)
  dump: ""              # directory for a dump of all scans and pose changes ("" = off)
  map: ""               # directory for map.ply + trajectory.tum at the end ("" = off)
server:
  listen: 127.0.0.1     # anything but loopback needs a token (--token, or one is generated)
  port: 8080
  open_viewer: false
  exit_when_done: false # keep serving the finished map until Ctrl-C
