#pragma once
// Simulates the nodding scanner at one robot pose: ray casting every beam of
// every 2D scan of the sweep against the arena, with the scanner's tilt at the
// beam's own time, then the sensor models (range noise, dropouts, actuator
// readings with noise and latency). Parallel over 2D scans on an explicit
// number of threads; every scan has its own random stream, so the result does
// not depend on the thread count.

#include <cstdint>
#include <vector>

#include "rescuemap/core/transform.hpp"
#include "rescuemap/sensor/laser_scanner.hpp"
#include "rescuemap/sensor/nodding_scanner.hpp"
#include "rescuemap/sensor/tilt_actuator.hpp"
#include "rescuemap/sim/arena.hpp"

namespace rescuemap {

struct SimulatedSweep {
  ScanGeometry geometry;
  std::vector<Scan2D> scans;
  std::vector<ActuatorSample> tilt;
};

// t0: sweep start (s). seed + stream_id select the random streams (e.g. the stop index).
SimulatedSweep simulate_sweep(const Arena& arena, const Transform& T_world_robot, const NoddingScannerParams& sensor,
                              double t0, std::uint64_t seed, std::uint64_t stream_id, int threads);

}  // namespace rescuemap
