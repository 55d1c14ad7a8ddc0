#include "rescuemap/sensor/assembly.hpp"

#include <algorithm>
#include <cmath>
#include <string>

#include "rescuemap/core/error.hpp"

namespace rescuemap {

void AssemblyParams::validate() const {
  require_in_range("assembly.actuator_latency_s", actuator_latency_s, 0.0, 1.0);
  require_in_range("assembly.max_extrapolation_s", max_extrapolation_s, 0.0, 1.0);
}

namespace {

// Linear interpolation of the tilt readings at time t (clamped extrapolation
// with the end segments' slope up to max_extra seconds). Returns false if t is
// further outside. `hint` speeds up the monotone queries of one scan.
bool interpolate_tilt(std::span<const ActuatorSample> tilt, double t, double max_extra, std::size_t& hint,
                      double& angle) {
  const std::size_t n = tilt.size();
  if (t < tilt.front().stamp - max_extra || t > tilt.back().stamp + max_extra) return false;
  if (hint >= n - 1 || tilt[hint].stamp > t) {
    const auto it = std::upper_bound(tilt.begin(), tilt.end(), t,
                                     [](double v, const ActuatorSample& s) { return v < s.stamp; });
    hint = static_cast<std::size_t>(std::max<std::ptrdiff_t>(0, (it - tilt.begin()) - 1));
  }
  while (hint + 2 < n && tilt[hint + 1].stamp <= t) ++hint;
  hint = std::min(hint, n - 2);
  const ActuatorSample& a = tilt[hint];
  const ActuatorSample& b = tilt[hint + 1];
  const double s = (t - a.stamp) / (b.stamp - a.stamp);
  angle = a.angle + s * (b.angle - a.angle);
  return true;
}

}  // namespace

AssemblyResult assemble_scan(std::span<const Scan2D> scans, const ScanGeometry& geometry,
                             std::span<const ActuatorSample> tilt, const MountParams& mount,
                             const AssemblyParams& params) {
  params.validate();
  mount.validate();
  if (tilt.size() < 2) throw InvalidArgument("assemble_scan: need at least 2 actuator readings, got " +
                                             std::to_string(tilt.size()));
  for (std::size_t i = 1; i < tilt.size(); ++i)
    if (!(tilt[i].stamp > tilt[i - 1].stamp))
      throw InvalidArgument("assemble_scan: actuator reading " + std::to_string(i) +
                            " is not later than the one before (stamps must increase strictly)");

  // Beam directions in the scanner frame, computed once.
  std::vector<Eigen::Vector3d> dirs(geometry.num_beams);
  for (std::size_t j = 0; j < geometry.num_beams; ++j) {
    const double a = geometry.beam_angle(j);
    dirs[j] = Eigen::Vector3d(std::cos(a), std::sin(a), 0.0);
  }
  const Transform T_robot_tilt = to_transform(mount.tilt_in_robot);
  const Transform T_tilt_scanner = to_transform(mount.scanner_in_tilt);

  AssemblyResult result;
  std::size_t total = 0;
  for (const Scan2D& s : scans) total += s.ranges.size();
  result.cloud.reserve(total);
  if (params.keep_intensity) result.cloud.intensity.reserve(total);

  std::size_t hint = 0;
  for (std::size_t k = 0; k < scans.size(); ++k) {
    const Scan2D& scan = scans[k];
    if (scan.ranges.size() != geometry.num_beams)
      throw InvalidArgument("assemble_scan: scan " + std::to_string(k) + " has " +
                            std::to_string(scan.ranges.size()) + " ranges, geometry says " +
                            std::to_string(geometry.num_beams));
    for (std::size_t j = 0; j < geometry.num_beams; ++j) {
      ++result.beams;
      const float r = scan.ranges[j];
      if (!geometry.valid(r)) {
        ++result.invalid;
        continue;
      }
      const double t = scan.stamp + geometry.time_increment * static_cast<double>(j) + params.actuator_latency_s;
      double theta = 0.0;
      if (!interpolate_tilt(tilt, t, params.max_extrapolation_s, hint, theta)) {
        ++result.outside_actuator;
        continue;
      }
      const Eigen::Vector3d p_tilt = T_tilt_scanner * (static_cast<double>(r) * dirs[j]);
      const Eigen::Vector3d p_axis = Eigen::AngleAxisd(theta, Eigen::Vector3d::UnitY()) * p_tilt;
      result.cloud.points.push_back((T_robot_tilt * p_axis).cast<float>());
      if (params.keep_intensity) result.cloud.intensity.push_back(static_cast<float>(k));
    }
  }
  return result;
}

}  // namespace rescuemap
