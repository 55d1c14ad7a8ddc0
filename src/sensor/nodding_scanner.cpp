#include "rescuemap/sensor/nodding_scanner.hpp"

#include <cmath>

namespace rescuemap {

std::vector<double> NoddingScannerParams::scan_stamps(double t0) const {
  const ScanGeometry g = scanner.geometry();
  const double scan_duration = g.time_increment * static_cast<double>(g.num_beams - 1);
  const double period = 1.0 / scanner.scan_rate_hz;
  std::vector<double> stamps;
  for (long k = 0;; ++k) {
    const double t = static_cast<double>(k) * period;
    if (t + scan_duration > tilt.sweep_time_s + 1e-9) break;
    stamps.push_back(t0 + t);
  }
  return stamps;
}

}  // namespace rescuemap
