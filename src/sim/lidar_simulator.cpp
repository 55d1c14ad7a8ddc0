#include "rescuemap/sim/lidar_simulator.hpp"

#include <cmath>
#include <vector>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include "rescuemap/core/error.hpp"
#include "rescuemap/sensor/rng.hpp"

namespace rescuemap {

namespace {
constexpr std::uint64_t kStreamLidar = 0x11DA;  // any constant distinct from the other streams
}  // namespace

PointCloud simulate_lidar_turn(const Arena& arena, const Transform& T_world_sensor, const SpinningLidarParams& lidar,
                               std::uint64_t seed, std::uint64_t stream_id, int threads) {
  lidar.validate();
  require_in_range("threads", threads, 1, 256);
  const std::size_t firings = lidar.beams_per_turn();
  const auto rings = static_cast<std::size_t>(lidar.rings);
  std::vector<Point3f> pts(firings * rings, Point3f::Zero());
  std::vector<unsigned char> valid(pts.size(), 0);
  const Eigen::Vector3d origin = T_world_sensor.translation();
  const Eigen::Matrix3d R = T_world_sensor.linear();
  auto fire = [&](std::size_t a) {
    Rng rng = Rng::derived(seed, kStreamLidar, stream_id, a);
    for (std::size_t r = 0; r < rings; ++r) {
      const Eigen::Vector3d dir = lidar.direction(static_cast<int>(r), a);
      double range = arena.cast(origin, R * dir, lidar.range_max + 1.0);
      if (!std::isfinite(range)) continue;
      if (lidar.noise) {
        if (rng.bernoulli(lidar.dropout_probability)) continue;
        range += rng.normal(0.0, lidar.range_noise_sigma);
      }
      if (range < lidar.range_min || range > lidar.range_max) continue;
      pts[a * rings + r] = (range * dir).cast<float>();
      valid[a * rings + r] = 1;
    }
  };
  tbb::task_arena pool(threads);
  pool.execute([&] {
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, firings, 64), [&](const tbb::blocked_range<std::size_t>& b) {
      for (std::size_t a = b.begin(); a != b.end(); ++a) fire(a);
    });
  });
  PointCloud out;
  if (lidar.keep_invalid) {
    out.points = std::move(pts);
    return out;
  }
  for (std::size_t i = 0; i < pts.size(); ++i)
    if (valid[i]) out.points.push_back(pts[i]);
  return out;
}

}  // namespace rescuemap
