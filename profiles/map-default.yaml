# rescuemap map: the default profile. Every key is optional; a missing key keeps
# the default of its parameter struct (include/rescuemap/mapping/mapper_params.hpp,
# icp/icp_params.hpp), and the values below ARE those defaults. CLI flags override
# this file; `rescuemap map --print-config [--profile FILE] [flags]` prints the result.
# Out-of-range values are refused with the allowed range. Units: metres, degrees.

strategy: metascan        # odometry | pairwise | pairwise-iterated | metascan
threads: 1                # worker threads [1, 256]; poses are identical for every count
min_points: 20            # a scan with fewer points after the voxel reduction is rejected [3, 1e9]
search_backend: kdtree    # index over the previous scan for pairwise (brute, kdtree, nanoflann, ann, flann, ...)
metascan_backend: incremental  # metascan index: incremental (grows per scan), or a backend above rebuilt per scan

icp:                      # the ICP layer (SYSTEM.md §4)
  minimizer: svd          # svd | ortho | quat | dualquat (point-to-plane: not in the mapper yet)
  max_dist: 0.25          # m, correspondence distance of the first iteration (thesis fMaxDist) (0, 1e6]
  shrink: 1.0             # factor on max_dist after each iteration, (0, 1]; 1 = fixed distance
  min_dist: 0.0           # m, lower bound of the shrinking distance
  max_iterations: 50      # thesis iErrorThreshold [1, 100000]
  epsilon: 1.0e-08        # m^2, stop when the change of the mean squared error falls below
  kernel: none            # robust weights: none | huber | geman-mcclure
  kernel_scale: 0.05      # m, Huber threshold / Geman-McClure scale

voxel:                    # reduction of every scan before matching (one point per cube)
  size: 0.0               # m, cube edge [0, 100]; 0 = off
  mode: centroid          # centroid | first

sparse_map:               # Holz & Behnke 2010: a point joins the map only if no map point is within min_dist
  enabled: true           # false = the metascan keeps every registered point
  min_dist: 0.01          # m, d_min [1e-4, 10] (thesis minDist = 10 mm)

rejection:                # a rejected scan keeps its odometry pose and is not merged; the run goes on
  max_jump_translation: 5.0    # m, largest plausible odometry step between consecutive scans [0.001, 1e6]
  max_jump_rotation_deg: 60.0  # deg, largest plausible odometry rotation between consecutive scans [0.001, 180]
  min_inlier_ratio: 0.3        # correspondence share (ICP inliers / scan points) below which a scan is rejected [0, 1]

iterate:                  # pairwise-iterated ("Paarweise Registrierung II"): passes over the chain at the end
  max_passes: 10          # [1, 1000]
  tolerance_m: 0.0001     # m: stop when no pose moved more than this in a pass [0, 10]
  tolerance_deg: 0.01     # deg [0, 180]

relax:                    # global relaxation in finish(): loop closing, then pose-graph LM over the scan graph
  enabled: false          # off by default (docs/mapping.md: what it changes on hannover1 / the bunny)
  loop_closure_dist: 0.0  # m, loop candidates: earlier scans whose scanner lies within this distance; 0 = no loop search [0, 1e4]
  loop_min_gap: 10        # a loop candidate is at least this many scans back [1, 1e6]
  loop_max_per_scan: 1    # loop registrations tried per scan, nearest first [1, 1000]
  loop_min_inlier_ratio: 0.5  # correspondence share a loop registration needs to become an edge [0, 1]
  max_iterations: 50      # Levenberg-Marquardt iterations [1, 10000]
  outlier_m: 0.1          # m: a registration edge the relaxed poses contradict by more is switched off [1e-6, 1e4]
  outlier_deg: 1.0        # deg, the same in rotation [1e-6, 180]

input:                    # applied when reading a scan directory (not to a dump, which holds what was mapped)
  min_range: 0.0          # m, drop points closer than this to the scanner; 0 = off [0, 1e4]
  max_range: 0.0          # m, drop points farther than this; 0 = off [0, 1e4]
