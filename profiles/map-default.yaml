# rescuemap map profile. Every key is optional: a missing key keeps the default of its
# parameter struct (the schemas in include/rescuemap/mapping/mapper_schema.hpp; docs/config.md
# is the table). CLI flags override a profile; `rescuemap map --print-config [--profile FILE]
# [flags]` prints the effective configuration in this form, and profiles/map-default.yaml is
# that output for the defaults (a test checks it). Out-of-range values are refused with the
# allowed range. Units: metres, degrees where a key says _deg.

strategy: metascan             # odometry | pairwise | pairwise-iterated | metascan: registration strategy (SYSTEM.md section 5, thesis 4.3)
threads: 1                     # worker threads (ICP, sparse map); poses are identical for every count [1, 256]
min_points: 20                 # a scan with fewer points after the voxel reduction is rejected [3, 1e9]
search_backend: kdtree         # index over the previous scan for pairwise (brute, kdtree, nanoflann, ann, flann, ...)
metascan_backend: kdtree       # metascan index: incremental (grows per scan), or a backend above rebuilt per scan
metascan_crop: true            # rebuild the metascan index over the map points within reach of the scan only (a ball around the guess; a result that moved beyond metascan_crop_margin is registered against the whole map)
metascan_crop_margin: 2.0      # x icp.max_dist, how far a registration may move the scan before the crop cannot vouch for it (the crop's radius is the scan's largest range + (1 + margin) x icp.max_dist) [0, 100]

search:                        # settings of both indexes (search_backend, metascan_backend): leaf size; flann-rand accuracy
  leaf_size: 0                 # bucket size of the tree backends (kdtree, nanoflann, ann, flann, incremental); 0 = each backend's tuned default [0, 256]
  trees: 4                     # flann-rand: randomised trees (Muja & Lowe 2009) [1, 64]
  checks: 64                   # flann-rand: leaves checked per query [1, 1e6]

icp:                           # the ICP layer (SYSTEM.md section 4); the first stopping rule that fires ends the loop
  minimizer: gicp              # svd | ortho | quat | dualquat | plane | gicp | vgicp: closed-form step: Arun 1987, Horn 1988, Horn 1987, Walker 1991, point-to-plane, GICP, voxelised GICP (Koide 2021)
  max_dist: 0.0                # m, correspondence distance of the first iteration (thesis fMaxDist); 0 = adaptive (mapper: section adaptive) [0, 1e6]
  shrink: 1.0                  # factor on max_dist after each iteration; 1 = fixed distance (0, 1]
  min_dist: 0.0                # m, lower bound of the shrinking distance (at most max_dist; > 0 when shrink < 1) [0, 1e6]
  max_iterations: 150          # thesis iErrorThreshold [1, 1e5]
  epsilon: 0.0                 # m^2, absolute rule: stop when the change of the MSE falls below; 0 = off [0, 1e6]
  relative_mse: 1.0e-06        # stop when |dMSE| < relative_mse x MSE (scale-free); 0 = off [0, 1]
  rotation_eps: 1.0e-06        # rad, stop when the last increment rotates less than this ... [0, 1]
  translation_eps: 0.0         # m, ... and translates less than this; 0 = rotation_eps x RMS radius of the scan [0, 1e6]
  kernel: none                 # none | huber | geman-mcclure: robust weights of the residuals
  kernel_scale: 0.0            # m, Huber threshold / Geman-McClure scale; 0 = estimated every iteration (Huber 1.345, Geman-McClure 3.85 x 1.4826 x median residual) [1e-9, 1e6] or 0 = estimated
  vgicp_resolution: 0.0        # m, VGICP's cube edge; 0 = the median distance of the target's points to their covariance.k-th neighbour (the mapper: of the first scan) [1e-6, 1e6] or 0 = derived
  covariance:                  # GICP, VGICP: the per-point covariances of both clouds (Segal et al. 2009, eigenvalues (epsilon, 1, 1))
    k: 20                      # neighbours of each point, itself included (Open3D: 20) [3, 1000]
    epsilon: 0.01              # eigenvalue along the normal relative to 1 in the plane (Segal et al. 2009: 1e-3) [1e-9, 1]
    max_dist: 0.0              # m, neighbours farther away are ignored; 0 = unbounded [0, 1e6]

voxel:                         # reduction of every scan before matching (one point per cube)
  size: 0.0                    # m, cube edge; 0 = derived from the first scan (adaptive.voxel), or off [0, 100]
  mode: centroid               # centroid | first: the point a cube keeps: the centroid of its points, or the first

sparse_map:                    # Holz & Behnke 2010: a point joins the map only if no map point is within min_dist
  enabled: true                # false = the metascan keeps every registered point
  min_dist: 0.01               # m, d_min (thesis minDist = 10 mm) [1e-4, 10]

adaptive:                      # data-adaptive rules (mapping/adaptive.hpp, docs/mapping.md "Adaptive defaults")
  initial_max_dist: 1.0        # m, correspondence distance before the first sample (KISS-ICP initial_threshold) (0, 1e6]
  min_max_dist: 0.0            # m, lower bound; 0 = min_voxels x the voxel size (no voxel: the first scan's median point spacing) [0, 1e6]
  min_voxels: 1.0              # lower bound in voxel edges when min_max_dist = 0 [0, 1000]
  max_max_dist: 0.0            # m, upper bound; 0 = none [0, 1e6]
  sigma_factor: 3.0            # distance = factor x sigma of the model deviation (KISS-ICP: 3) (0, 100]
  min_motion: 0.0              # m, a smaller model deviation is not counted (KISS-ICP min_motion_th) [0, 1e6]
  range_quantile: 0.95         # quantile of the point ranges that stands for the scan's range (0, 1]
  shrink_iterations: 10        # with icp.shrink = 1: iterations from the adaptive distance down to the lower bound; 0 = fixed [0, 1e5]
  voxel: true                  # derive the voxel size from the first scan when voxel.size = 0; false = no reduction
  voxel_points: 8000           # the derived voxel keeps about this many points of the first scan [100, 1e8]
  sparse_fraction: 0.5         # with a derived voxel, the sparse map's d_min is at least this share of the voxel edge [0, 10]

rejection:                     # a rejected scan keeps its odometry pose and is not merged; the run goes on
  max_jump_translation: 5.0    # m, largest plausible odometry step between consecutive scans [0.001, 1e6]
  max_jump_rotation_deg: 60.0  # deg, largest plausible odometry rotation between consecutive scans [0.001, 180]
  min_inlier_ratio: 0.3        # correspondence share (ICP inliers / scan points) below which a scan is rejected [0, 1]
  bridge: true                 # a scan that fails the share test right after one rejected for its share alone is registered against that one and placed by the pair when it passes (pairwise-iterated: not used)
  bridge_min_inlier_ratio: 0.15 # the share the rejected scan must have reached for the bridge [0, 1]

iterate:                       # pairwise-iterated ("Paarweise Registrierung II"): passes over the chain at the end
  max_passes: 10               # passes over the chain at most [1, 1000]
  tolerance_m: 0.0001          # m, stop when no pose moved more than this in a pass [0, 10]
  tolerance_deg: 0.01          # deg, the same in rotation [0, 180]

relax:                         # global relaxation in finish(), LUM-style (mapper_params.hpp): links + pose-graph LM, in rounds
  enabled: false               # off by default: on hannover1 0.0009 m better on the revisits for 2.5x the time (docs/mapping.md)
  link_dist: 10.0              # m, link scans whose scanner positions are within this; 0 = only the graph's own edges [0, 1e4]
  link_min_gap: 2              # a link joins scans at least this many apart in the sequence (1 = consecutive too) [1, 1e6]
  link_max_per_scan: 4         # links per scan, nearest first [1, 1000]
  link_min_overlap: 0.5        # inlier share a link registration needs [0, 1]
  link_iterations: 20          # ICP iterations of a link registration (0 = icp.max_iterations) [0, 1e5]
  rounds: 3                    # rounds of link registration + relaxation [1, 100]
  round_tolerance_m: 0.01      # m, stop when no pose moved more than this in a round [0, 1e4]
  round_tolerance_deg: 0.1     # deg, the same in rotation [0, 180]
  max_iterations: 50           # Levenberg-Marquardt iterations per relaxation [1, 1e4]
  outlier_m: 0.0               # m, a registration edge the relaxed poses contradict by more is switched off; 0 = twice the final correspondence distance [1e-6, 1e4] or 0 = derived
  outlier_deg: 1.0             # deg, the same in rotation [1e-6, 180]

loop:                          # online loop closing while mapping (loop_closure.hpp; metascan and pairwise)
  enabled: true                # search for loops while mapping
  async: true                  # verify scan j's candidates on a second thread while scan j+1 is registered; apply after its merge (false: within scan j's add_scan; docs/mapping.md)
  min_gap: 30                  # a loop candidate is at least this many scans back ... [1, 1e6]
  excursion: true              # ... or fewer, when the run left the search radius in between (a loop shorter than min_gap scans)
  min_excursion_gap: 10        # scans back at least for such a candidate (keeps the verification submap off its neighbours) [1, 1e6]
  min_radius: 4.0              # m, search radius right after a closed loop [0, 1e4]
  max_radius: 30.0             # m, largest search radius (>= min_radius) [0, 1e4]
  sigma_factor: 3.0            # search radius = factor x position sigma propagated along the graph [0, 100]
  max_candidates: 2            # position candidates verified per scan, nearest first [0, 100]
  descriptor: true             # also verify the best Scan Context match (Kim & Kim 2018)
  descriptor_max_distance: 0.3 # Scan Context distance a descriptor candidate needs [0, 1]
  submap_half_width: 2         # verification target: scans i-w .. i+w [0, 100]
  verify_max_dist: 2.0         # m, first correspondence distance of the verification ICP [1e-6, 1e4]
  verify_min_dist: 0.3         # m, final one (<= verify_max_dist) [1e-6, 1e4]
  verify_iterations: 40        # ICP iterations of a verification [1, 1e4]
  min_overlap: 0.5             # inlier share at the final distance a loop edge needs [0, 1]
  refine: false                # register a verified edge again with the mapper's minimiser down to its final distance
  agree_m: 0.3                 # m, an edge this close to the current poses is taken at once [0, 1e4]
  agree_deg: 1.5               # deg, the same in rotation [0, 180]
  consistency_m: 0.5           # m, cycle check of two pending edges [0, 1e4]
  consistency_deg: 2.0         # deg, the same in rotation [0, 180]
  confirm_window: 8            # scans within which a pending edge must be confirmed [1, 1e6]
  drift_translation: 0.02      # m/m, sigma per metre travelled, per axis (uncertainty model) [0, 1]
  floor_translation: 0.02      # m, sigma per step [0, 10]
  drift_rotation_deg: 0.5      # deg/m, sigma per metre travelled [0, 90]
  floor_rotation_deg: 0.3      # deg, sigma per step [0, 90]
  scan_context_rings: 20       # radial bins of the descriptor [2, 200]
  scan_context_sectors: 60     # angular bins of the descriptor [4, 720]
  scan_context_max_radius: 40.0 # m, points farther away are left out [1e-6, 1e4]
  scan_context_height_offset: 2.0 # m, below the scanner where heights start [0, 100]

input:                         # applied when reading a scan directory (not to a dump, which holds what was mapped)
  min_range: 0.0               # m, drop points closer than this to the scanner; 0 = off [0, 1e4]
  max_range: 0.0               # m, drop points farther than this; 0 = off (else larger than min_range) [0, 1e4]
