// 3D assembly against exact geometry: 2D scans of known planes, synthesised
// here by analytic ray-plane intersection (independent of the simulator),
// must assemble into exactly those planes.

#include <cmath>

#include <Eigen/Eigenvalues>
#include <gtest/gtest.h>

#include "rescuemap/core/error.hpp"
#include "rescuemap/sensor/assembly.hpp"
#include "rescuemap/sensor/nodding_scanner.hpp"
#include "rescuemap/sensor/raw_stop.hpp"
#include "rescuemap/sensor/rng.hpp"
#include "rescuemap/core/units.hpp"

using namespace rescuemap;

namespace {


struct Plane {
  Eigen::Vector3d n;  // unit
  double d;           // n·p = d
};

// The scanner pose for tilt theta, built by hand from the mount's translations
// (the mounts below have no rotations), not through MountParams.
Eigen::Isometry3d scanner_pose(const MountParams& m, double theta) {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.translate(Eigen::Vector3d(m.tilt_in_robot.x, m.tilt_in_robot.y, m.tilt_in_robot.z));
  T.rotate(Eigen::AngleAxisd(theta, Eigen::Vector3d::UnitY()));
  T.translate(Eigen::Vector3d(m.scanner_in_tilt.x, m.scanner_in_tilt.y, m.scanner_in_tilt.z));
  return T;
}

// Exact ranges to `plane` for every beam of every scan of the sweep starting at t0;
// the tilt follows params.tilt.true_angle at each beam's own time.
std::vector<Scan2D> scan_plane(const NoddingScannerParams& p, const Plane& plane, double t0) {
  const ScanGeometry g = p.scanner.geometry();
  std::vector<Scan2D> scans;
  for (double stamp : p.scan_stamps(t0)) {
    Scan2D s;
    s.stamp = stamp;
    for (std::size_t j = 0; j < g.num_beams; ++j) {
      const double t = stamp + g.time_increment * static_cast<double>(j);
      const Eigen::Isometry3d T = scanner_pose(p.mount, p.tilt.true_angle(t - t0));
      const double a = g.beam_angle(j);
      const Eigen::Vector3d o = T.translation(), u = T.linear() * Eigen::Vector3d(std::cos(a), std::sin(a), 0);
      const double denom = plane.n.dot(u);
      double r = denom != 0.0 ? (plane.d - plane.n.dot(o)) / denom : -1.0;
      if (!(r > g.range_min && r < g.range_max)) r = 0.0;  // no return
      s.ranges.push_back(static_cast<float>(r));
    }
    scans.push_back(std::move(s));
  }
  return scans;
}

Plane fit_plane(const PointCloud& c) {
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  for (const auto& p : c.points) mean += p.cast<double>();
  mean /= static_cast<double>(c.size());
  Eigen::Matrix3d C = Eigen::Matrix3d::Zero();
  for (const auto& p : c.points) {
    const Eigen::Vector3d d = p.cast<double>() - mean;
    C += d * d.transpose();
  }
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(C);
  Eigen::Vector3d n = es.eigenvectors().col(0);
  return Plane{n, n.dot(mean)};
}

NoddingScannerParams exact_sensor() {
  NoddingScannerParams p;
  p.scanner.noise = false;
  p.scanner.range_resolution = 0.0;
  p.scanner.step_deg = 1.0;  // fewer beams: fast under sanitizers
  p.tilt.noise = false;
  p.tilt.latency_s = 0.02;
  p.mount.tilt_in_robot = Pose6{0.2, -0.05, 0.4, 0, 0, 0};
  p.mount.scanner_in_tilt = Pose6{0.03, 0.01, 0.06, 0, 0, 0};
  return p;
}

}  // namespace

TEST(Assembly, WallAtKnownDistanceAndAngleComesOutAsThatPlane) {
  const NoddingScannerParams p = exact_sensor();
  // A wall 2.5 m ahead, turned 25° about z and leaning back 10°.
  const Eigen::Vector3d n = (Eigen::AngleAxisd(25 * kDeg, Eigen::Vector3d::UnitZ()) *
                             Eigen::AngleAxisd(-10 * kDeg, Eigen::Vector3d::UnitY()) * Eigen::Vector3d::UnitX())
                                .normalized();
  const Plane wall{n, 2.5};
  const double t0 = 100.0;
  const auto scans = scan_plane(p, wall, t0);
  Rng rng(1);
  const auto tilt = p.tilt.readings(t0, rng);
  AssemblyParams ap;
  ap.actuator_latency_s = p.tilt.latency_s;
  const AssemblyResult r = assemble_scan(scans, p.scanner.geometry(), tilt, p.mount, ap);
  ASSERT_GT(r.cloud.size(), 5000u);
  EXPECT_EQ(r.outside_actuator, 0u);
  EXPECT_EQ(r.beams, r.cloud.size() + r.invalid);
  double worst = 0.0;
  for (const auto& q : r.cloud.points) worst = std::max(worst, std::abs(n.dot(q.cast<double>()) - wall.d));
  EXPECT_LT(worst, 2e-5);  // float storage of points only
  Plane fit = fit_plane(r.cloud);
  if (fit.n.dot(n) < 0) fit = Plane{-fit.n, -fit.d};
  EXPECT_LT(std::acos(std::min(1.0, fit.n.dot(n))), 1e-5);
  EXPECT_NEAR(fit.d, 2.5, 1e-5);
}

TEST(Assembly, FloorComesOutAtGroundHeight) {
  const NoddingScannerParams p = exact_sensor();
  const Plane floor{Eigen::Vector3d::UnitZ(), 0.0};
  const auto scans = scan_plane(p, floor, 0.0);
  Rng rng(1);
  AssemblyParams ap;
  ap.actuator_latency_s = p.tilt.latency_s;
  const AssemblyResult r = assemble_scan(scans, p.scanner.geometry(), p.tilt.readings(0.0, rng), p.mount, ap);
  ASSERT_GT(r.cloud.size(), 1000u);
  for (const auto& q : r.cloud.points) ASSERT_NEAR(q.z(), 0.0, 2e-5);
}

TEST(Assembly, UncompensatedActuatorLatencyBendsThePlane) {
  NoddingScannerParams p = exact_sensor();
  p.tilt.latency_s = 0.1;
  const Plane wall{Eigen::Vector3d::UnitX(), 2.0};
  const auto scans = scan_plane(p, wall, 0.0);
  Rng rng(1);
  const auto tilt = p.tilt.readings(0.0, rng);
  const AssemblyResult wrong = assemble_scan(scans, p.scanner.geometry(), tilt, p.mount, AssemblyParams{});
  double worst = 0.0;
  for (const auto& q : wrong.cloud.points) worst = std::max(worst, std::abs(q.x() - 2.0));
  EXPECT_GT(worst, 0.01);  // 0.1 s of a 10°/s sweep: 1° of tilt error
  AssemblyParams ap;
  ap.actuator_latency_s = 0.1;
  const AssemblyResult right = assemble_scan(scans, p.scanner.geometry(), tilt, p.mount, ap);
  for (const auto& q : right.cloud.points) ASSERT_NEAR(q.x(), 2.0, 2e-5);
}

TEST(Assembly, DropsNoReturnAndOutOfWindowReadings) {
  NoddingScannerParams p = exact_sensor();
  const ScanGeometry g = p.scanner.geometry();
  std::vector<Scan2D> scans(1);
  scans[0].stamp = 1.0;
  scans[0].ranges.assign(g.num_beams, 1.0f);
  scans[0].ranges[0] = 0.0f;                                            // Hokuyo error code
  scans[0].ranges[1] = static_cast<float>(g.range_max + 1.0);           // max+ no return
  scans[0].ranges[2] = std::numeric_limits<float>::quiet_NaN();
  scans[0].ranges[3] = 0.01f;                                           // below range_min
  std::vector<ActuatorSample> tilt = {{0.0, 0.0}, {10.0, 0.0}};
  const AssemblyResult r = assemble_scan(scans, g, tilt, p.mount);
  EXPECT_EQ(r.invalid, 4u);
  EXPECT_EQ(r.cloud.size(), g.num_beams - 4);
  // Beams beyond the actuator readings (plus the allowed extrapolation) are dropped, not guessed.
  scans[0].stamp = 20.0;
  const AssemblyResult late = assemble_scan(scans, g, tilt, p.mount);
  EXPECT_EQ(late.cloud.size(), 0u);
  EXPECT_EQ(late.outside_actuator, g.num_beams - 4);
}

TEST(Assembly, RejectsInconsistentInput) {
  NoddingScannerParams p = exact_sensor();
  const ScanGeometry g = p.scanner.geometry();
  std::vector<Scan2D> scans(1);
  scans[0].ranges.assign(g.num_beams - 1, 1.0f);
  std::vector<ActuatorSample> tilt = {{0.0, 0.0}, {1.0, 0.0}};
  EXPECT_THROW(assemble_scan(scans, g, tilt, p.mount), InvalidArgument);
  scans[0].ranges.assign(g.num_beams, 1.0f);
  std::vector<ActuatorSample> bad = {{0.0, 0.0}, {0.0, 0.1}};
  EXPECT_THROW(assemble_scan(scans, g, bad, p.mount), InvalidArgument);
  EXPECT_THROW(assemble_scan(scans, g, std::vector<ActuatorSample>{{0.0, 0.0}}, p.mount), InvalidArgument);
  AssemblyParams ap;
  ap.actuator_latency_s = -1;
  EXPECT_THROW(assemble_scan(scans, g, tilt, p.mount, ap), InvalidArgument);
}

TEST(RawStop, OdometryGuessUsesImuAttitudeAndZeroHeight) {
  RawStop s;
  s.odometry = Odometry2D{1.0, 2.0, 0.5};
  s.imu = ImuAttitude{0.1, -0.05};
  const Transform T = T_odom_robot(s);
  EXPECT_DOUBLE_EQ(T.translation().z(), 0.0);
  EXPECT_NEAR(T.translation().x(), 1.0, 1e-12);
  const Pose6 p = pose6_from_transform(T);
  EXPECT_NEAR(p.roll, 0.1, 1e-12);
  EXPECT_NEAR(p.pitch, -0.05, 1e-12);
  EXPECT_NEAR(p.yaw, 0.5, 1e-12);
}
