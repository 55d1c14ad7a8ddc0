#include "rescuemap/sim/scan_simulator.hpp"

#include <cmath>

#include "rescuemap/core/error.hpp"
#include "rescuemap/core/parallel.hpp"
#include "rescuemap/sensor/rng.hpp"

namespace rescuemap {

namespace {
// Random stream ids (any distinct constants).
constexpr std::uint64_t kStreamScan = 0x5CA2;
constexpr std::uint64_t kStreamTilt = 0x7117;
}  // namespace

SimulatedSweep simulate_sweep(const Arena& arena, const Transform& T_world_robot, const NoddingScannerParams& sensor,
                              double t0, std::uint64_t seed, std::uint64_t stream_id, int threads) {
  sensor.validate();
  require_in_range("threads", threads, 1, 256);
  SimulatedSweep out;
  out.geometry = sensor.scanner.geometry();
  const ScanGeometry& g = out.geometry;
  {
    Rng rng = Rng::derived(seed, kStreamTilt, stream_id);
    out.tilt = sensor.tilt.readings(t0, rng);
  }
  const std::vector<double> stamps = sensor.scan_stamps(t0);
  out.scans.resize(stamps.size());

  // Beam directions in the scanner frame and the fixed parts of the chain
  // T_world_scanner(θ) = T_world_tilt · Ry(θ) · T_tilt_scanner.
  std::vector<Eigen::Vector3d> dirs(g.num_beams);
  for (std::size_t j = 0; j < g.num_beams; ++j) dirs[j] = Eigen::Vector3d(std::cos(g.beam_angle(j)), std::sin(g.beam_angle(j)), 0);
  const Transform T_world_tilt = T_world_robot * to_transform(sensor.mount.tilt_in_robot);
  const Transform T_tilt_scanner = to_transform(sensor.mount.scanner_in_tilt);
  const double t_max = g.range_max + 1e-3;

  auto simulate_scan = [&](std::size_t k) {
    Scan2D& scan = out.scans[k];
    scan.stamp = stamps[k];
    scan.ranges.resize(g.num_beams);
    Rng rng = Rng::derived(seed, kStreamScan, stream_id, k);
    for (std::size_t j = 0; j < g.num_beams; ++j) {
      const double t = scan.stamp + g.time_increment * static_cast<double>(j);
      const double theta = sensor.tilt.true_angle(t - t0);
      const Eigen::Matrix3d Ry = Eigen::AngleAxisd(theta, Eigen::Vector3d::UnitY()).toRotationMatrix();
      const Eigen::Vector3d origin = T_world_tilt * (Ry * T_tilt_scanner.translation());
      const Eigen::Vector3d dir = T_world_tilt.linear() * (Ry * (T_tilt_scanner.linear() * dirs[j]));
      scan.ranges[j] = sensor.scanner.measure(arena.cast(origin, dir, t_max), rng);
    }
  };
  for_each_block(threads, stamps.size(), simulate_scan);
  return out;
}

}  // namespace rescuemap
