# mapping3DDumpPlayback (thesis Slam3DLoadDumpModule): replay a dump through the
# mapper (same or other parameters) and serve the result.
#   rescuemap serve --profile mapping3DDumpPlayback --input rescuemap_dump
profile: mapping3DDumpPlayback
source:
  type: dump
  input: rescuemap_dump
  pace: max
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
