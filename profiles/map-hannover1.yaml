# rescuemap map profile for ../shared/data/hannover1_scans000-065 (outdoor, 3-DoF wheel odometry,
# 18-48 cm consecutive residuals: a wide first correspondence distance that shrinks).
strategy: metascan
icp:
  max_dist: 1.0
  shrink: 0.9
  min_dist: 0.15
  max_iterations: 60
voxel:
  size: 0.15
sparse_map:
  min_dist: 0.1
rejection:
  max_jump_translation: 5.0
  max_jump_rotation_deg: 60.0
  min_inlier_ratio: 0.3
input:
  min_range: 0.5
