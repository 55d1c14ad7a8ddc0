# rescuemap map profile for hannover1-like outdoor runs (nodding 2D scanner, 12-22k points per scan, ranges to
# 30 m, 3-DoF wheel odometry with 18-48 cm consecutive residuals and heading drift). Measured on
# ../shared/data hannover1 000-214 (docs/mapping.md): every scan accepted, online loop closing closes the
# revisits (51 pairs: 0.124 m mean median distance, 2 broken; 3DTK LUM 0.129 m / 2).
# Matching on a 20 cm voxel grid with a FIXED 0.75 m correspondence distance (3DTK's -d 75): a distance
# shrinking to 0.2 m loses the pairs on the sparse far field and drifts three times more. The metascan's
# index is a kd-tree rebuilt per scan over the sparse (10 cm) metascan.
strategy: metascan
threads: 2
metascan_backend: kdtree
icp:
  max_dist: 0.75
  shrink: 1.0
  min_dist: 0.0
  max_iterations: 60
  epsilon: 1.0e-07
voxel:
  size: 0.2
sparse_map:
  min_dist: 0.1
rejection:
  max_jump_translation: 5.0
  max_jump_rotation_deg: 60.0
  min_inlier_ratio: 0.3
input:
  min_range: 0.5
