# mapping3DServerAlone (thesis "mapping3dServerAlone"): mapping and display on one
# machine: maps the simulated arena and opens the viewer in the local browser
# (xdg-open, else chromium; the URL is printed if neither works).
profile: mapping3DServerAlone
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
server:
  listen: 127.0.0.1
  port: 8080
  open_viewer: true
