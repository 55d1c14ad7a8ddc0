# rescuemap map profile for ../shared/data/3dtk_dat (81k-point tilting SICK scans, indoor).
# Invalid returns: max-range "no return" points at 32.76 m and near points under 0.48 m.
strategy: metascan
# The distance shrinks to 3 cm: with 5 cm it stopped short of the 2009 slam6D frames' map (median
# point-to-plane residual 20.7 mm vs 20.4 mm), with 3 cm it is better (19.6 mm; docs/mapping.md).
icp:
  max_dist: 0.25
  shrink: 0.9
  min_dist: 0.03
  max_iterations: 50
voxel:
  size: 0.05
sparse_map:
  min_dist: 0.03
# The correspondence share is counted at the final 3 cm distance, where 5 cm voxel centroids against the
# 3 cm sparse map give 20-25 % on these scans: the reject threshold sits below that.
rejection:
  min_inlier_ratio: 0.15
input:
  min_range: 0.48
  max_range: 30.0
