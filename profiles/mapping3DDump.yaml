# mapping3DDump (thesis Slam3DDumpModule): map and serve as mapping3DServer, and
# also dump every 3D scan and every pose change, so the run can be replayed with
# mapping3DDumpPlayback. Restarting with the same dump directory resumes the run
# without losing completed scans (a killed run's dump is read to its last
# complete record).
profile: mapping3DDump
source:
  type: simulation
  pace: real
  seed: 1
mapper:                 # the keys of a map profile (profiles/map-default.yaml, docs/config.md)
  strategy: metascan
  threads: 1
  voxel:
    size: 0.05          # m, voxel reduction before matching (0 = off): keeps a live run at the robot's pace
sinks:
  publish: true
  dump: rescuemap_dump  # directory (dump.rmd; dump.rmd.part while running)
  resume: true
  map: rescuemap_dump/map
server:
  listen: 127.0.0.1
  port: 8080
