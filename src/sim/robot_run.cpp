#include "rescuemap/sim/robot_run.hpp"

#include <cmath>

#include "rescuemap/core/error.hpp"
#include "rescuemap/core/rotation.hpp"
#include "rescuemap/sensor/rng.hpp"
#include "rescuemap/sim/scan_simulator.hpp"
#include "rescuemap/core/units.hpp"

namespace rescuemap {

namespace {

constexpr std::uint64_t kStreamPath = 0x9A7;
constexpr std::uint64_t kStreamOdom = 0x0D0;

double wrap(double a) { return std::atan2(std::sin(a), std::cos(a)); }

// Point and direction at arc length s along the closed polygon.
void along_loop(const std::vector<Eigen::Vector2d>& loop, double s, Eigen::Vector2d& p, Eigen::Vector2d& dir) {
  double perimeter = 0.0;
  for (std::size_t i = 0; i < loop.size(); ++i) perimeter += (loop[(i + 1) % loop.size()] - loop[i]).norm();
  s = std::fmod(s, perimeter);
  for (std::size_t i = 0; i < loop.size(); ++i) {
    const Eigen::Vector2d a = loop[i], b = loop[(i + 1) % loop.size()];
    const double len = (b - a).norm();
    // A stop within 1 mm of a corner faces the next leg (the robot turns in place there).
    if (s < len - 1e-3 || i + 1 == loop.size()) {
      dir = (b - a) / len;
      p = a + dir * std::min(s, len);
      return;
    }
    s -= len;
  }
}

// The robot standing at (x, y, yaw) on the arena's surfaces: z, roll and
// pitch from the heights under its four wheel contact points.
Transform pose_on_ground(const Arena& arena, double x, double y, double yaw, const PathParams& path) {
  const double hl = path.footprint_half_length, hw = path.footprint_half_width;
  const double c = std::cos(yaw), s = std::sin(yaw);
  auto height = [&](double fx, double fy) {
    const double h = arena.ground_height(x + c * fx - s * fy, y + s * fx + c * fy);
    return std::isfinite(h) ? h : 0.0;
  };
  const double fl = height(hl, hw), fr = height(hl, -hw), rl = height(-hl, hw), rr = height(-hl, -hw);
  const double z = 0.25 * (fl + fr + rl + rr);
  // REP 103: positive pitch tilts the nose down, positive roll lifts the left side.
  const double pitch = -std::atan2(0.5 * ((fl + fr) - (rl + rr)), 2.0 * hl);
  const double roll = std::atan2(0.5 * ((fl + rl) - (fr + rr)), 2.0 * hw);
  return make_transform(rotation_from_rpy(roll, pitch, yaw), Eigen::Vector3d(x, y, z));
}

}  // namespace

RobotRun::RobotRun(SimulationParams params, std::uint64_t seed) : params_(std::move(params)), seed_(seed) {
  params_.validate();
  arena_ = std::make_shared<const Arena>(build_arena(params_.arena, seed_));
  const Arena& arena = *arena_;
  const PathParams& pp = params_.path;
  const OdometryNoiseParams& on = params_.odometry;

  double perimeter = 0.0;
  for (std::size_t i = 0; i < arena.loop.size(); ++i)
    perimeter += (arena.loop[(i + 1) % arena.loop.size()] - arena.loop[i]).norm();
  // laps − 1 whole loops before the final `loops` (simulation_params.hpp). The stops
  // lie on one continuous arc, so every random stream below is drawn stop by stop and
  // the first stops of a longer run are those of a shorter one (laps = 1: as before).
  const double loops_total = static_cast<double>(pp.laps - 1) + pp.loops;
  const auto n = static_cast<std::size_t>(std::floor(loops_total * perimeter / pp.stop_spacing_m + 1e-9)) + 1;

  // Ground truth: stops along the centre line with seeded jitter.
  Rng path_rng = Rng::derived(seed_, kStreamPath);
  std::vector<Eigen::Vector3d> planar(n);  // x, y, yaw
  for (std::size_t i = 0; i < n; ++i) {
    // Position on the centre line; heading along the chord between the points
    // half a spacing behind and ahead, so at a corner the robot turns in two
    // steps of about 45° (a robot cuts the corner rather than turning 90° in place).
    const double s = static_cast<double>(i) * pp.stop_spacing_m;
    Eigen::Vector2d p, dir, behind, ahead, unused;
    along_loop(arena.loop, s, p, unused);
    along_loop(arena.loop, s + 0.5 * pp.stop_spacing_m, ahead, unused);
    along_loop(arena.loop, s + perimeter - 0.5 * pp.stop_spacing_m, behind, unused);
    dir = (ahead - behind).normalized();
    const double lateral = std::clamp(path_rng.normal(0.0, pp.lateral_jitter_m), -2 * pp.lateral_jitter_m,
                                      2 * pp.lateral_jitter_m);
    const double dyaw = std::clamp(path_rng.normal(0.0, pp.yaw_jitter_deg), -2 * pp.yaw_jitter_deg,
                                   2 * pp.yaw_jitter_deg) * kDeg;
    const Eigen::Vector2d q = p + lateral * Eigen::Vector2d(-dir.y(), dir.x());
    planar[i] = Eigen::Vector3d(q.x(), q.y(), wrap(std::atan2(dir.y(), dir.x()) + dyaw));
  }

  // Odometry: integrate corrupted planar steps (see odometry_model.hpp).
  Rng odo_rng = Rng::derived(seed_, kStreamOdom);
  stops_.resize(n);
  double stamp = 0.0;
  Eigen::Vector3d odo = planar[0];
  for (std::size_t i = 0; i < n; ++i) {
    StopPlan& sp = stops_[i];
    sp.truth = pose_on_ground(arena, planar[i].x(), planar[i].y(), planar[i].z(), pp);
    if (i > 0) {
      const Eigen::Vector3d a = planar[i - 1], b = planar[i];
      const double ca = std::cos(a.z()), sa = std::sin(a.z());
      const Eigen::Vector2d d_world = b.head<2>() - a.head<2>();
      double dx = ca * d_world.x() + sa * d_world.y();
      double dy = -sa * d_world.x() + ca * d_world.y();
      double dth = wrap(b.z() - a.z());
      const double dist = d_world.norm();
      stamp += dist / pp.speed_mps + std::abs(dth) / 0.5;  // turning at 0.5 rad/s
      // Draw all numbers every step, so the stream does not depend on the branches.
      const double n_scale = odo_rng.normal(), n_lat = odo_rng.normal(), n_rot = odo_rng.normal(),
                   n_rot_m = odo_rng.normal(), u_slip = odo_rng.uniform(), u_st = odo_rng.uniform(0.3, 1.0),
                   u_sy = odo_rng.uniform(0.3, 1.0), u_sign = odo_rng.uniform();
      if (on.enabled) {
        const double scale = 1.0 + on.trans_bias + on.trans_noise * n_scale;
        dx *= scale;
        dy = dy * scale + on.lateral_noise * dist * n_lat;
        dth += on.rot_noise * std::abs(dth) * n_rot + (on.rot_noise_per_m_deg * n_rot_m + on.heading_drift_deg_per_m) *
                                                          kDeg * dist;
        const bool rough = arena.in_rough_zone(a.head<2>()) || arena.in_rough_zone(b.head<2>());
        if (u_slip < (rough ? on.slip_probability_rough : on.slip_probability)) {
          ++slip_events_;
          dx += on.slip_trans_m * u_st;  // the wheels turned, the robot did not move as far
          dth += (u_sign < 0.5 ? -1.0 : 1.0) * on.slip_yaw_deg * kDeg * u_sy;
        }
      }
      const double co = std::cos(odo.z()), so = std::sin(odo.z());
      odo += Eigen::Vector3d(co * dx - so * dy, so * dx + co * dy, dth);
      odo.z() = wrap(odo.z());
    }
    stamp += pp.settle_s;
    sp.stamp = stamp;
    stamp += params_.sensor.tilt.sweep_time_s;
    sp.odometry = Odometry2D{odo.x(), odo.y(), odo.z()};
    const Eigen::Vector3d rpy = rpy_from_rotation(sp.truth.linear());
    const double imu_sigma = on.enabled ? on.imu_sigma_deg * kDeg : 0.0;
    const double n_roll = odo_rng.normal(), n_pitch = odo_rng.normal();
    sp.imu = ImuAttitude{rpy.x() + imu_sigma * n_roll, rpy.y() + imu_sigma * n_pitch};
  }
}

Transform RobotRun::odometry_pose(std::size_t i) const {
  const StopPlan& sp = stops_.at(i);
  return make_transform(rotation_from_rpy(sp.imu.roll, sp.imu.pitch, sp.odometry.yaw),
                        Eigen::Vector3d(sp.odometry.x, sp.odometry.y, 0.0));
}

RawStop RobotRun::raw_stop(std::size_t i) const {
  const StopPlan& sp = stops_.at(i);
  SimulatedSweep sweep = simulate_sweep(*arena_, sp.truth, params_.sensor, sp.stamp, seed_, i, params_.threads);
  RawStop r;
  r.index = static_cast<int>(i);
  r.stamp = sp.stamp;
  r.odometry = sp.odometry;
  r.imu = sp.imu;
  r.geometry = sweep.geometry;
  r.mount = params_.sensor.mount;
  r.actuator_latency_s = params_.sensor.tilt.latency_s;  // the driver is calibrated
  r.tilt = std::move(sweep.tilt);
  r.scans = std::move(sweep.scans);
  return r;
}

SimulatedStop RobotRun::stop(std::size_t i) const {
  const RawStop raw = raw_stop(i);
  SimulatedStop s;
  s.index = raw.index;
  s.stamp = raw.stamp;
  s.cloud = assemble_stop(raw).cloud;
  s.T_world_robot_true = stops_[i].truth;
  s.T_odom_robot = T_odom_robot(raw);
  return s;
}

}  // namespace rescuemap
