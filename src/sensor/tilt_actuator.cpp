#include "rescuemap/sensor/tilt_actuator.hpp"

#include <algorithm>
#include <cmath>

#include "rescuemap/core/error.hpp"
#include "rescuemap/sensor/sensor_schema.hpp"
#include "rescuemap/sensor/rng.hpp"
#include "rescuemap/core/units.hpp"

namespace rescuemap {

namespace {
}

void TiltActuatorParams::validate() const {
  config::check(tilt_actuator_schema(), *this, "tilt.");  // every range (sensor_schema.hpp)
  if (end_deg <= start_deg)
    throw InvalidArgument("tilt.end_deg must be greater than tilt.start_deg (the sweep goes forward)");
}

double TiltActuatorParams::true_angle(double t) const {
  const double s = std::clamp(t / sweep_time_s, 0.0, 1.0);
  return (start_deg + (end_deg - start_deg) * s) * kDeg;
}

std::vector<ActuatorSample> TiltActuatorParams::readings(double t0, Rng& rng) const {
  // Samples are taken at t0 + m·dt (so the sweep's corners at 0 and
  // sweep_time_s fall on samples and linear interpolation of exact readings is
  // exact) and arrive latency_s later. Three extra samples on either side cover
  // beams near the ends after latency correction.
  const auto m_end = static_cast<long>(std::ceil(sweep_time_s * sample_rate_hz - 1e-9));
  const double dt = sweep_time_s / static_cast<double>(m_end);
  std::vector<ActuatorSample> out;
  out.reserve(static_cast<std::size_t>(m_end + 7));
  for (long m = -3; m <= m_end + 3; ++m) {
    const double t_true = static_cast<double>(m) * dt;
    double a = true_angle(t_true);
    if (noise) a += angle_noise_deg * kDeg * rng.normal();
    if (resolution_deg > 0.0) a = std::round(a / (resolution_deg * kDeg)) * (resolution_deg * kDeg);
    out.push_back(ActuatorSample{t0 + t_true + latency_s, a});
  }
  return out;
}

}  // namespace rescuemap
