#include "rescuemap/sensor/laser_scanner.hpp"

#include <cmath>
#include <limits>

#include "rescuemap/core/error.hpp"
#include "rescuemap/sensor/sensor_schema.hpp"
#include "rescuemap/sensor/rng.hpp"
#include "rescuemap/core/units.hpp"

namespace rescuemap {

namespace {
}

void LaserScannerParams::validate() const {
  config::check(laser_scanner_schema(), *this, "scanner.");  // every range (sensor_schema.hpp)
  require_in_range("scanner.range_max", range_max, range_min + 1e-3, 100.0);  // above range_min
}

ScanGeometry LaserScannerParams::geometry() const {
  ScanGeometry g;
  // Beams are centred on x: floor(fov/step) intervals, the remainder split evenly.
  const auto intervals = static_cast<std::size_t>(std::floor(fov_deg / step_deg + 1e-9));
  g.num_beams = intervals + 1;
  g.angle_increment = step_deg * kDeg;
  g.angle_min = -0.5 * static_cast<double>(intervals) * g.angle_increment;
  // The mirror turns once per scan; the FOV takes mirror_fraction of the turn.
  g.time_increment = intervals == 0 ? 0.0 : mirror_fraction / scan_rate_hz / static_cast<double>(intervals);
  g.range_min = range_min;
  g.range_max = range_max;
  return g;
}

double LaserScannerParams::range_sigma(double range) const {
  return range <= noise_near_limit ? noise_sigma_near : noise_relative_far * range;
}

float LaserScannerParams::no_return_value() const {
  return no_return == NoReturn::kZero ? 0.0f : static_cast<float>(range_max + 1.0);
}

float LaserScannerParams::measure(double true_range, Rng& rng) const {
  if (!std::isfinite(true_range) || true_range > range_max) return no_return_value();
  double r = true_range;
  if (noise) {
    // Draw both numbers always, so one beam's outcome does not shift the
    // random stream of the next (keeps datasets stable under small changes).
    const double u = rng.uniform();
    const double n = rng.normal();
    if (u < dropout_probability) return no_return_value();
    r += range_sigma(true_range) * n;
  }
  if (range_resolution > 0.0) r = std::round(r / range_resolution) * range_resolution;
  if (r < range_min) return no_return == NoReturn::kZero ? 0.0f : static_cast<float>(range_min * 0.5);
  if (r > range_max) return no_return_value();
  return static_cast<float>(r);
}

}  // namespace rescuemap
