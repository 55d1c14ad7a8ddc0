#include "rescuemap/sensor/laser_scanner.hpp"

#include <cmath>
#include <limits>

#include "rescuemap/core/error.hpp"
#include "rescuemap/sensor/rng.hpp"
#include "rescuemap/core/units.hpp"

namespace rescuemap {

namespace {
}

void LaserScannerParams::validate() const {
  require_in_range("scanner.fov_deg", fov_deg, 1.0, 360.0);
  require_in_range("scanner.step_deg", step_deg, 0.01, 10.0);
  require_in_range("scanner.range_min", range_min, 0.0, 10.0);
  require_in_range("scanner.range_max", range_max, range_min + 1e-3, 100.0);
  require_in_range("scanner.scan_rate_hz", scan_rate_hz, 0.1, 1000.0);
  require_in_range("scanner.mirror_fraction", mirror_fraction, 0.0, 1.0);
  require_in_range("scanner.noise_sigma_near", noise_sigma_near, 0.0, 1.0);
  require_in_range("scanner.noise_near_limit", noise_near_limit, 0.0, 100.0);
  require_in_range("scanner.noise_relative_far", noise_relative_far, 0.0, 0.5);
  require_in_range("scanner.range_resolution", range_resolution, 0.0, 0.1);
  require_in_range("scanner.dropout_probability", dropout_probability, 0.0, 1.0);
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
