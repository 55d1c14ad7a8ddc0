# rescuemap map profile for ../shared/data/hannover1_scans000-065 (outdoor, 3-DoF wheel odometry,
# 18-48 cm consecutive residuals: a wide first correspondence distance that shrinks).
# Speed (docs/mapping.md): matching on a 30 cm voxel grid, ICP stops at |dMSE| < 1e-5 m^2 (at most 30
# iterations), and the metascan's index is a kd-tree rebuilt per scan over the sparse (10 cm) metascan.
strategy: metascan
threads: 2
metascan_backend: kdtree
icp:
  max_dist: 1.0
  shrink: 0.85
  min_dist: 0.2
  max_iterations: 30
  epsilon: 1.0e-05
voxel:
  size: 0.3
sparse_map:
  min_dist: 0.1
rejection:
  max_jump_translation: 5.0
  max_jump_rotation_deg: 60.0
  min_inlier_ratio: 0.3
input:
  min_range: 0.5
