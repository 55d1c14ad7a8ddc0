#pragma once
// Simulates one turn of a spinning LiDAR (SpinningLidarParams) at a fixed
// pose: every beam ray-cast against the arena's mesh, then the range noise,
// dropouts and invalid returns of the sensor model. No motion during the turn
// (a robot that stops to scan, as the nodding scanner's runs do). Parallel over
// firings on an explicit number of threads; each firing has its own random
// stream, so the cloud does not depend on the thread count.

#include <cstdint>

#include "rescuemap/core/point_cloud.hpp"
#include "rescuemap/core/transform.hpp"
#include "rescuemap/sensor/spinning_lidar.hpp"
#include "rescuemap/sim/arena.hpp"

namespace rescuemap {

// Points in the sensor frame, firing-major (ring fastest), as a driver writes
// them; with keep_invalid every beam gives a point, invalid ones at (0, 0, 0).
PointCloud simulate_lidar_turn(const Arena& arena, const Transform& T_world_sensor, const SpinningLidarParams& lidar,
                               std::uint64_t seed, std::uint64_t stream_id, int threads);

}  // namespace rescuemap
