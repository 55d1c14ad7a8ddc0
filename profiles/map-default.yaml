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

icp:                      # the ICP layer (SYSTEM.md §4); the first stopping rule that fires ends the loop
  minimizer: svd          # svd | ortho | quat | dualquat | plane | gicp
  max_dist: 0.25          # m, correspondence distance of the first iteration (thesis fMaxDist) (0, 1e6]
  shrink: 1.0             # factor on max_dist after each iteration, (0, 1]; 1 = fixed distance
  min_dist: 0.0           # m, lower bound of the shrinking distance
  max_iterations: 50      # thesis iErrorThreshold [1, 100000]
  epsilon: 0.0            # m^2, absolute rule: stop when the change of the MSE falls below; 0 = off
  relative_mse: 1.0e-06   # stop when |dMSE| < relative_mse x MSE (scale-free); 0 = off
  rotation_eps: 1.0e-06   # rad, stop when the last increment rotates less than this ...
  translation_eps: 0.0    # m, ... and translates less than this; 0 = rotation_eps x RMS radius of the scan
  kernel: none            # robust weights: none | huber | geman-mcclure
  kernel_scale: 0.0       # m, Huber threshold / Geman-McClure scale; 0 = estimated every iteration (1.4826 x median residual)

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

relax:                    # global relaxation in finish(), LUM-style (mapper_params.hpp): links + pose-graph LM, in rounds
  enabled: false          # off by default: with online loop closing it gave hannover1 0.0007 m for 2.3x the CPU (docs/mapping.md)
  link_dist: 10.0         # m, link scans whose scanner positions are within this; 0 = only the graph's own edges [0, 1e4]
  link_min_gap: 2         # a link joins scans at least this many apart in the sequence (1 = consecutive too) [1, 1e6]
  link_max_per_scan: 4    # links per scan, nearest first [1, 1000]
  link_min_overlap: 0.5   # inlier share a link registration needs [0, 1]
  link_iterations: 20     # ICP iterations of a link registration (0 = icp.max_iterations) [0, 100000]
  rounds: 3               # rounds of link registration + relaxation [1, 100]
  round_tolerance_m: 0.01 # m: stop when no pose moved more than this in a round [0, 1e4]
  round_tolerance_deg: 0.1  # deg [0, 180]
  max_iterations: 50      # Levenberg-Marquardt iterations per relaxation [1, 10000]
  outlier_m: 0.1          # m: a registration edge the relaxed poses contradict by more is switched off [1e-6, 1e4]
  outlier_deg: 1.0        # deg, the same in rotation [1e-6, 180]

loop:                     # online loop closing while mapping (loop_closure.hpp; metascan and pairwise)
  enabled: true
  min_gap: 30             # a loop candidate is at least this many scans back [1, 1e6]
  excursion: true         # or fewer, when the run left the search radius in between (small places, laps)
  min_excursion_gap: 10   # but at least this many scans back [1, 1e6]
  min_radius: 4.0         # m, search radius right after a closed loop [0, 1e4]
  max_radius: 30.0        # m, largest search radius [min_radius, 1e4]
  sigma_factor: 3.0       # search radius = factor x position sigma propagated along the graph [0, 100]
  max_candidates: 2       # position candidates verified per scan, nearest first [0, 100]
  descriptor: true        # also verify the best Scan Context match (Kim & Kim 2018)
  descriptor_max_distance: 0.3  # Scan Context distance a descriptor candidate needs [0, 1]
  submap_half_width: 2    # verification target: scans i-w .. i+w [0, 100]
  verify_max_dist: 2.0    # m, first correspondence distance of the verification ICP (0, 1e4]
  verify_min_dist: 0.3    # m, final one (0, verify_max_dist]
  verify_iterations: 40   # [1, 10000]
  min_overlap: 0.5        # inlier share at the final distance a loop edge needs [0, 1]
  agree_m: 0.3            # m: an edge this close to the current poses is taken at once [0, 1e4]
  agree_deg: 1.5          # deg [0, 180]
  consistency_m: 0.5      # m: cycle check of two pending edges [0, 1e4]
  consistency_deg: 2.0    # deg [0, 180]
  confirm_window: 8       # scans within which a pending edge must be confirmed [1, 1e6]
  drift_translation: 0.02 # sigma per metre travelled, per axis (uncertainty model) [0, 1]
  floor_translation: 0.02 # m per step [0, 10]
  drift_rotation_deg: 0.5 # deg of sigma per metre travelled [0, 90]
  floor_rotation_deg: 0.3 # deg per step [0, 90]
  scan_context_rings: 20  # [2, 200]
  scan_context_sectors: 60  # [4, 720]
  scan_context_max_radius: 40.0  # m (0, 1e4]
  scan_context_height_offset: 2.0  # m below the scanner where heights start [0, 100]

input:                    # applied when reading a scan directory (not to a dump, which holds what was mapped)
  min_range: 0.0          # m, drop points closer than this to the scanner; 0 = off [0, 1e4]
  max_range: 0.0          # m, drop points farther than this; 0 = off [0, 1e4]
