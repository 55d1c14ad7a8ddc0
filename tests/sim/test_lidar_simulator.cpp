// The spinning-LiDAR sensor model: geometry of the rings, returns on the
// arena's surfaces, invalid returns at (0, 0, 0), determinism.

#include <cmath>

#include <gtest/gtest.h>

#include "rescuemap/core/error.hpp"
#include "rescuemap/core/rotation.hpp"
#include "rescuemap/sim/arena.hpp"
#include "rescuemap/sim/lidar_simulator.hpp"

namespace rescuemap::lidar_tests {
namespace {

// In the lane on the south side, 0.6 m above the floor, heading east.
Transform sensor_pose() { return make_transform(rotation_from_rpy(0.0, 0.0, 0.1), Eigen::Vector3d(1.5, -0.6, 0.6)); }

SpinningLidarParams coarse() {
  SpinningLidarParams p;
  p.rings = 16;
  p.azimuth_step_deg = 1.0;  // 360 firings: fast under ASan
  return p;
}

TEST(SpinningLidar, RingDirectionsSpanTheElevationsAndTheTurn) {
  const SpinningLidarParams p;  // HDL-32E-like
  EXPECT_EQ(p.beams_per_turn(), 1800u);
  const double deg = 3.14159265358979323846 / 180.0;
  EXPECT_NEAR(std::asin(p.direction(0, 0).z()), p.elevation_min_deg * deg, 1e-12);
  EXPECT_NEAR(std::asin(p.direction(31, 0).z()), p.elevation_max_deg * deg, 1e-12);
  const Eigen::Vector3d d = p.direction(10, 450);  // 90 degrees: +y
  EXPECT_NEAR(d.x(), 0.0, 1e-12);
  EXPECT_GT(d.y(), 0.0);
  EXPECT_NEAR(d.norm(), 1.0, 1e-12);
}

TEST(SpinningLidar, NoiseFreeReturnsLieOnTheArenaAndInvalidOnesAtTheOrigin) {
  const Arena arena = build_arena(ArenaParams{}, 3);
  SpinningLidarParams p = coarse();
  p.noise = false;
  const PointCloud c = simulate_lidar_turn(arena, sensor_pose(), p, 1, 0, 1);
  ASSERT_EQ(c.size(), p.beams_per_turn() * static_cast<std::size_t>(p.rings));
  std::size_t invalid = 0;
  for (std::size_t i = 0; i < c.size(); ++i) {
    const Point3f& q = c.points[i];
    if (q == Point3f::Zero()) {
      ++invalid;
      continue;
    }
    if (i % 7 != 0) continue;  // the brute-force surface distance is slow: a sample
    const Eigen::Vector3f w = (sensor_pose() * q.cast<double>()).cast<float>();
    EXPECT_LT(distance_to_arena(arena, w), 1e-3) << i;
  }
  // Some upper-ring beams pass over the 1.2 m walls into the sky: invalid, but kept.
  EXPECT_GT(invalid, 0u);
  EXPECT_LT(invalid, c.size());
  p.keep_invalid = false;
  const PointCloud valid = simulate_lidar_turn(arena, sensor_pose(), p, 1, 0, 1);
  EXPECT_EQ(valid.size(), c.size() - invalid);
}

TEST(SpinningLidar, RangeNoiseHasTheConfiguredSigmaAndThreadsDoNotMatter) {
  const Arena arena = build_arena(ArenaParams{}, 3);
  SpinningLidarParams p = coarse();
  p.range_noise_sigma = 0.02;
  const PointCloud noisy = simulate_lidar_turn(arena, sensor_pose(), p, 5, 2, 1);
  const PointCloud noisy3 = simulate_lidar_turn(arena, sensor_pose(), p, 5, 2, 3);
  ASSERT_EQ(noisy.points, noisy3.points);
  p.noise = false;
  const PointCloud exact = simulate_lidar_turn(arena, sensor_pose(), p, 5, 2, 1);
  ASSERT_EQ(noisy.size(), exact.size());
  double sum = 0.0;
  std::size_t n = 0;
  for (std::size_t i = 0; i < exact.size(); ++i) {
    if (exact.points[i] == Point3f::Zero() || noisy.points[i] == Point3f::Zero()) continue;
    const double dr = noisy.points[i].cast<double>().norm() - exact.points[i].cast<double>().norm();
    sum += dr * dr;
    ++n;
  }
  ASSERT_GT(n, 1000u);
  EXPECT_NEAR(std::sqrt(sum / static_cast<double>(n)), 0.02, 0.002);
}

TEST(SpinningLidar, BadParamsAreRejected) {
  SpinningLidarParams p;
  p.rings = 0;
  EXPECT_THROW(p.validate(), InvalidArgument);
  p = SpinningLidarParams{};
  p.elevation_max_deg = p.elevation_min_deg - 1.0;
  EXPECT_THROW(p.validate(), InvalidArgument);
  p = SpinningLidarParams{};
  p.azimuth_step_deg = 0.0;
  EXPECT_THROW(p.validate(), InvalidArgument);
}

}  // namespace
}  // namespace rescuemap::lidar_tests
