#include "rescuemap/sensor/spinning_lidar.hpp"

#include <cmath>
#include <numbers>

#include "rescuemap/core/error.hpp"

namespace rescuemap {

void SpinningLidarParams::validate() const {
  require_in_range("lidar.rings", rings, 1, 256);
  require_in_range("lidar.elevation_min_deg", elevation_min_deg, -90.0, 90.0);
  require_in_range("lidar.elevation_max_deg", elevation_max_deg, elevation_min_deg, 90.0);
  require_in_range("lidar.azimuth_step_deg", azimuth_step_deg, 1e-3, 10.0);
  require_in_range("lidar.range_min", range_min, 0.0, 1e4);
  require_in_range("lidar.range_max", range_max, range_min, 1e4);
  require_in_range("lidar.range_noise_sigma", range_noise_sigma, 0.0, 10.0);
  require_in_range("lidar.dropout_probability", dropout_probability, 0.0, 1.0);
}

std::size_t SpinningLidarParams::beams_per_turn() const {
  return static_cast<std::size_t>(std::lround(360.0 / azimuth_step_deg));
}

Eigen::Vector3d SpinningLidarParams::direction(int ring, std::size_t firing) const {
  const double deg = std::numbers::pi / 180.0;
  const double el = rings == 1 ? elevation_min_deg
                               : elevation_min_deg + (elevation_max_deg - elevation_min_deg) * ring / (rings - 1);
  const double az = azimuth_step_deg * static_cast<double>(firing);
  const double ce = std::cos(el * deg);
  return Eigen::Vector3d(ce * std::cos(az * deg), ce * std::sin(az * deg), std::sin(el * deg));
}

}  // namespace rescuemap
