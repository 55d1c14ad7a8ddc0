#pragma once
// Simulated scenes the LiDAR benchmarks share (bench_lidar_registration, bench_lidar_run).

#include "rescuemap/sim/arena.hpp"

namespace rescuemap::bench {

// The rescue arena's layout scaled x4 to an outdoor-sized yard (24 x 17 m, 4 m walls):
// the largest the arena's parameter ranges allow (path_width <= 5 m).
inline ArenaParams outdoor_yard() {
  ArenaParams a;
  const double s = 4.0;
  a.path_width *= s;
  a.block_length *= s;
  a.block_width *= s;
  a.stepfield_length *= s;
  a.ramp_length *= s;
  a.wall_height = 4.0;
  a.stepfield_cell *= s;
  a.stepfield_max_height *= 2.0;
  a.fiducial_size *= 2.0;
  return a;
}

}  // namespace rescuemap::bench
