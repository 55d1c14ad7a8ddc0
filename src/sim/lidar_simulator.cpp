#include "rescuemap/sim/lidar_simulator.hpp"

#include <cmath>
#include <vector>

#include "rescuemap/core/error.hpp"
#include "rescuemap/core/parallel.hpp"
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
  for_each_range(threads, firings, 64, [&](std::size_t begin, std::size_t end) {
    for (std::size_t a = begin; a != end; ++a) fire(a);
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
