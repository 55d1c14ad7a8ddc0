# rescuemap map profile for ../shared/data/3dtk_dat (81k-point tilting SICK scans, indoor).
# Invalid returns: max-range "no return" points at 32.76 m and near points under 0.48 m.
strategy: metascan
icp:
  max_dist: 0.25
  shrink: 0.9
  min_dist: 0.05
  max_iterations: 50
voxel:
  size: 0.05
sparse_map:
  min_dist: 0.03
input:
  min_range: 0.48
  max_range: 30.0
