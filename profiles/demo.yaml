# rescuemap demo: the mapper settings of the built-in default job (`rescuemap demo`), as a
# map profile (the keys of profiles/map-default.yaml; a missing key keeps its default).
# The program carries this file compiled in (apps/rescuemap/CMakeLists.txt);
# `rescuemap demo --map-profile FILE` replaces it and flags (--voxel, --max-dist, --set
# KEY=VALUE, ...) override it. The simulated arena is profiles/sim-default.yaml.
threads: 2                # also the simulator's ray-casting threads in the demo

icp:
  # 0.25 m shrinking x0.93 per iteration to 5 cm (reached after 22 iterations), at most
  # 150. Point-to-point ICP slides only slowly along the arena's lanes (the walls and
  # floor hold it back; corners and clutter pull it along); with the faster x0.85 (5 cm
  # after 10 iterations) those features fell out of the correspondence distance first
  # and the scans stopped 1-6 cm short along the lane (docs/simulator.md: seeds 1-5,
  # metascan rotation error 0.46-0.99 deg -> 0.44-0.63 deg).
  max_dist: 0.25
  shrink: 0.93
  min_dist: 0.05
  max_iterations: 150
  # Point-to-plane (Chen & Medioni 1992): the arena is walls, floor and ramps, planes that
  # point-to-point ICP slides along. Seeds 1-5, metascan: ATE 1.3-1.7 cm and 0.21-0.28 deg
  # with it, 1.7-2.5 cm and 0.37-0.60 deg with svd (docs/simulator.md).
  minimizer: plane
  # Huber weights with the scale estimated every iteration (1.345 x 1.4826 x median
  # residual; docs/icp.md). A scan that sees new terrain (a corner, the ramps) has points
  # with no partner in the map, which the unweighted least squares let tilt it: in the
  # terrain arena (bench_terrain seeds 1-5) the metascan rotation error went from
  # 0.70-0.80 deg to 0.26-0.80 deg and the position error from 1.9-3.0 cm to 1.1-1.8 cm;
  # on the default arena (seeds 1-10) it is neutral: ATE 1.49 -> 1.43 cm mean (better on
  # 5 seeds, worse on 5), rotation 0.277 -> 0.268 deg mean (better on 7; docs/simulator.md),
  # for 13 % more mapping time. In the long-corridor laps (bench_sim_laps ... long) it is
  # better with online loop closing (coarse scanner, 6 seeds: median 4.9 -> 3.3 cm), but a
  # kernel also weighs down the few points that hold a scan along a corridor: one seed in
  # six breaks the metascan alone (34 cm; docs/mapping.md).
  kernel: huber

voxel:
  size: 0.05

sparse_map:
  min_dist: 0.03

rejection:
  # The robot turns up to about 90 deg between two stops at the arena's corners: a
  # plausible odometry step here, not a glitch to reject.
  max_jump_rotation_deg: 120.0
