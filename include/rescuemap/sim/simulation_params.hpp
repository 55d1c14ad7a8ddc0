#pragma once
// Everything a simulated robot run depends on (besides the seed).

#include "rescuemap/sensor/nodding_scanner.hpp"
#include "rescuemap/sim/arena.hpp"
#include "rescuemap/sim/odometry_model.hpp"

namespace rescuemap {

struct PathParams {
  double stop_spacing_m = 1.0;   // distance driven between stops
  double loops = 1.15;           // how far to drive, in loops of the lane centre line ("one loop and a bit")
  // Laps of a long run (issue 12): the robot drives round the lane loop laps − 1 more
  // times before the final `loops`, i.e. laps − 1 + loops loops in all, revisiting every
  // place once per lap; drift and slip keep accumulating in the odometry. The stops of a
  // run with more laps start with exactly the stops of one with fewer (same seed).
  int laps = 1;                  // [1, 50]
  double lateral_jitter_m = 0.05;  // sigma of the offset from the centre line (clamped to 2 sigma)
  double yaw_jitter_deg = 3.0;     // sigma of the heading offset from the lane direction
  double speed_mps = 0.3;        // driving speed (for the stamps)
  double settle_s = 1.0;         // pause before each sweep
  double footprint_half_length = 0.25;  // m, wheel contact points for the ground pose
  double footprint_half_width = 0.20;   // m

  void validate() const;
};

struct SimulationParams {
  ArenaParams arena;
  NoddingScannerParams sensor;
  PathParams path;
  OdometryNoiseParams odometry;
  int threads = 2;  // for the ray casting, [1, 256]

  void validate() const;
};

}  // namespace rescuemap
