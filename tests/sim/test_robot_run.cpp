// The simulated robot run: determinism by seed, exact ground truth, odometry
// error present and sized as configured.

#include <algorithm>
#include <cmath>

#include <gtest/gtest.h>

#include "rescuemap/core/error.hpp"
#include "rescuemap/core/transform.hpp"
#include "rescuemap/sensor/pose6.hpp"
#include "rescuemap/sim/robot_run.hpp"
#include "rescuemap/core/units.hpp"

using namespace rescuemap;

namespace {


// A coarser scanner so the tests stay fast under sanitizers (~20k beams per stop).
SimulationParams small_params() {
  SimulationParams p;
  p.sensor.scanner.step_deg = 1.0;
  p.sensor.scanner.scan_rate_hz = 10.0;
  return p;
}

double planar_yaw(const Transform& T) { return pose6_from_transform(T).yaw; }
double wrap(double a) { return std::atan2(std::sin(a), std::cos(a)); }

}  // namespace

TEST(RobotRun, DefaultRunIsOneLoopAndABit) {
  const RobotRun run(small_params(), 1);
  // 21.6 m loop × 1.15 at 1 m spacing.
  EXPECT_EQ(run.num_stops(), 25u);
  for (std::size_t i = 1; i < run.num_stops(); ++i) {
    const double step = (run.true_pose(i).translation() - run.true_pose(i - 1).translation()).head<2>().norm();
    EXPECT_GT(step, 0.6);
    EXPECT_LT(step, 1.4);
    EXPECT_GT(run.stamp(i), run.stamp(i - 1) + 9.0);
  }
  // It closes the loop: stop 22 is back near stop 0 (21.6 m later).
  EXPECT_LT((run.true_pose(22).translation() - run.true_pose(0).translation()).norm(), 0.8);
}

TEST(RobotRun, LapsDriveRoundAgainAndStartWithTheShorterRun) {
  const RobotRun one(small_params(), 7);
  SimulationParams p = small_params();
  p.path.laps = 3;
  const RobotRun three(p, 7);
  // 21.6 m loop × (2 + 1.15) at 1 m spacing: floor(68.04) + 1.
  ASSERT_EQ(three.num_stops(), 69u);
  // The first stops are those of the one-lap run, bit for bit (truth, odometry, IMU,
  // stamps, scans): the random streams are drawn stop by stop.
  for (std::size_t i = 0; i < one.num_stops(); ++i) {
    EXPECT_TRUE(one.true_pose(i).isApprox(three.true_pose(i), 0.0)) << i;
    EXPECT_TRUE(one.odometry_pose(i).isApprox(three.odometry_pose(i), 0.0)) << i;
    EXPECT_EQ(one.stamp(i), three.stamp(i)) << i;
  }
  const SimulatedStop a = one.stop(24), b = three.stop(24);
  ASSERT_EQ(a.cloud.size(), b.cloud.size());
  for (std::size_t i = 0; i < a.cloud.size(); ++i) ASSERT_EQ(a.cloud.points[i], b.cloud.points[i]);
  // Every stop of laps 2 and 3 stands within a stop spacing of a stop of lap 1 (the
  // places are revisited), while the odometry's drift keeps growing lap by lap.
  auto odo_error = [&](std::size_t i) {
    return (three.odometry_pose(i).translation() - three.true_pose(i).translation()).head<2>().norm();
  };
  for (std::size_t j = 22; j < three.num_stops(); ++j) {
    double nearest = 1e9;
    for (std::size_t i = 0; i < 22; ++i)
      nearest = std::min(nearest, (three.true_pose(j).translation() - three.true_pose(i).translation()).norm());
    EXPECT_LT(nearest, 1.0) << j;
  }
  EXPECT_GT(odo_error(68), odo_error(24));
  EXPECT_GT(odo_error(68), 0.5);  // metres off after three laps
}

TEST(RobotRun, DeterministicBySeedAndIndependentOfThreads) {
  SimulationParams p = small_params();
  p.threads = 1;
  const RobotRun a(p, 42);
  p.threads = 2;
  const RobotRun b(p, 42);
  const RobotRun c(small_params(), 43);
  const SimulatedStop sa = a.stop(3), sb = b.stop(3), sc = c.stop(3);
  ASSERT_EQ(sa.cloud.size(), sb.cloud.size());
  for (std::size_t i = 0; i < sa.cloud.size(); ++i) ASSERT_EQ(sa.cloud.points[i], sb.cloud.points[i]);
  EXPECT_TRUE(sa.T_odom_robot.isApprox(sb.T_odom_robot, 0.0));
  EXPECT_TRUE(sa.T_world_robot_true.isApprox(sb.T_world_robot_true, 0.0));
  EXPECT_FALSE(sa.T_odom_robot.isApprox(sc.T_odom_robot, 1e-6));
  EXPECT_NE(sa.cloud.size(), sc.cloud.size() + 1000000);  // keeps sc used
  bool same = sa.cloud.size() == sc.cloud.size();
  for (std::size_t i = 0; same && i < sa.cloud.size(); ++i) same = sa.cloud.points[i] == sc.cloud.points[i];
  EXPECT_FALSE(same);
}

TEST(RobotRun, GroundTruthIsExactWithoutNoise) {
  SimulationParams p = small_params();
  p.sensor.scanner.noise = false;
  p.sensor.scanner.range_resolution = 0.0;
  p.sensor.tilt.noise = false;
  const RobotRun run(p, 5);
  for (std::size_t i : {std::size_t{0}, std::size_t{4}, std::size_t{9}}) {  // flat, sideways ramp, after a corner
    const SimulatedStop s = run.stop(i);
    ASSERT_GT(s.cloud.size(), 5000u);
    const PointCloud w = transformed(s.cloud, s.T_world_robot_true);
    double worst = 0.0;
    for (std::size_t k = 0; k < w.size(); k += w.size() / 300) worst = std::max(worst, distance_to_arena(run.arena(), w.points[k]));
    EXPECT_LT(worst, 1e-4) << "stop " << i;
  }
}

TEST(RobotRun, GroundTruthWithinSensorNoise) {
  const RobotRun run(small_params(), 5);
  const SimulatedStop s = run.stop(2);
  const PointCloud w = transformed(s.cloud, s.T_world_robot_true);
  std::vector<double> d;
  for (std::size_t k = 0; k < w.size(); k += w.size() / 400) d.push_back(distance_to_arena(run.arena(), w.points[k]));
  std::sort(d.begin(), d.end());
  EXPECT_LT(d[d.size() / 2], 0.02);       // sigma 1 cm near, 1 % far
  EXPECT_LT(d[d.size() * 95 / 100], 0.08);
  EXPECT_GT(d[d.size() / 2], 0.0005);     // and the noise is really there
}

TEST(RobotRun, RobotStandsOnRampsRolledAndPitched) {
  const RobotRun run(small_params(), 1);
  double max_roll = 0, max_pitch = 0, max_z = 0;
  for (std::size_t i = 0; i < run.num_stops(); ++i) {
    const Pose6 q = pose6_from_transform(run.true_pose(i));
    max_roll = std::max(max_roll, std::abs(q.roll));
    max_pitch = std::max(max_pitch, std::abs(q.pitch));
    max_z = std::max(max_z, q.z);
  }
  EXPECT_GT(max_roll, 5 * kDeg);
  EXPECT_GT(max_pitch, 5 * kDeg);
  EXPECT_GT(max_z, 0.05);
  // Odometry reports z = 0 always.
  for (std::size_t i = 0; i < run.num_stops(); ++i) EXPECT_EQ(run.odometry_pose(i).translation().z(), 0.0);
}

TEST(RobotRun, OdometryErrorPresentWithDefaults) {
  const RobotRun run(small_params(), 1);
  const std::size_t last = run.num_stops() - 1;
  const double pos_err = (run.odometry_pose(last).translation() - run.true_pose(last).translation()).head<2>().norm();
  EXPECT_GT(pos_err, 0.3);
  EXPECT_GT(std::abs(wrap(planar_yaw(run.odometry_pose(last)) - planar_yaw(run.true_pose(last)))), 5 * kDeg);
  EXPECT_GT(run.slip_events(), 0u);
}

TEST(RobotRun, OdometryExactWhenDisabled) {
  SimulationParams p = small_params();
  p.odometry.enabled = false;
  const RobotRun run(p, 1);
  for (std::size_t i = 0; i < run.num_stops(); ++i) {
    const Pose6 o = pose6_from_transform(run.odometry_pose(i)), t = pose6_from_transform(run.true_pose(i));
    EXPECT_NEAR(o.x, t.x, 1e-9);
    EXPECT_NEAR(o.y, t.y, 1e-9);
    EXPECT_NEAR(wrap(o.yaw - t.yaw), 0.0, 1e-9);
    EXPECT_NEAR(o.roll, t.roll, 1e-9);
    EXPECT_NEAR(o.pitch, t.pitch, 1e-9);
  }
}

// Only the systematic heading drift: the heading error grows by exactly
// drift × distance driven.
TEST(RobotRun, HeadingDriftSizedAsConfigured) {
  SimulationParams p = small_params();
  OdometryNoiseParams& o = p.odometry;
  o.trans_bias = o.trans_noise = o.lateral_noise = o.rot_noise = o.rot_noise_per_m_deg = 0.0;
  o.slip_probability = o.slip_probability_rough = 0.0;
  o.heading_drift_deg_per_m = 0.5;
  const RobotRun run(p, 1);
  double dist = 0;
  for (std::size_t i = 1; i < 8; ++i) {
    dist += (run.true_pose(i).translation() - run.true_pose(i - 1).translation()).head<2>().norm();
    const double err = wrap(planar_yaw(run.odometry_pose(i)) - planar_yaw(run.true_pose(i)));
    EXPECT_NEAR(err, 0.5 * kDeg * dist, 1e-9) << "stop " << i;
  }
  EXPECT_EQ(run.slip_events(), 0u);
}

// Only the distance bias: odometry over-reads every step by exactly trans_bias.
TEST(RobotRun, DistanceBiasSizedAsConfigured) {
  SimulationParams p = small_params();
  OdometryNoiseParams& o = p.odometry;
  o.trans_noise = o.lateral_noise = o.rot_noise = o.rot_noise_per_m_deg = o.heading_drift_deg_per_m = 0.0;
  o.slip_probability = o.slip_probability_rough = 0.0;
  o.trans_bias = 0.1;
  const RobotRun run(p, 1);
  for (std::size_t i = 1; i < run.num_stops(); ++i) {
    const double d_true = (run.true_pose(i).translation() - run.true_pose(i - 1).translation()).head<2>().norm();
    const double d_odo = (run.odometry_pose(i).translation() - run.odometry_pose(i - 1).translation()).head<2>().norm();
    EXPECT_NEAR(d_odo, 1.1 * d_true, 1e-9);
  }
}

TEST(RobotRun, RefusesBadParams) {
  SimulationParams p;
  p.threads = 0;
  EXPECT_THROW(RobotRun(p, 1), InvalidArgument);
  p = SimulationParams{};
  p.path.stop_spacing_m = 0.0;
  EXPECT_THROW(RobotRun(p, 1), InvalidArgument);
  p = SimulationParams{};
  p.odometry.slip_probability = 2.0;
  EXPECT_THROW(RobotRun(p, 1), InvalidArgument);
  p = SimulationParams{};
  p.path.laps = 0;
  EXPECT_THROW(RobotRun(p, 1), InvalidArgument);
}

TEST(RobotRun, RawStopAssemblesToTheSameCloud) {
  const RobotRun run(small_params(), 9);
  const RawStop raw = run.raw_stop(1);
  const SimulatedStop s = run.stop(1);
  EXPECT_EQ(raw.scans.size(), 90u);  // 10 Hz × 9 s
  const AssemblyResult a = assemble_stop(raw);
  ASSERT_EQ(a.cloud.size(), s.cloud.size());
  EXPECT_EQ(a.cloud.points.back(), s.cloud.points.back());
  EXPECT_TRUE(T_odom_robot(raw).isApprox(s.T_odom_robot, 0.0));
  EXPECT_GT(a.invalid, 0u);  // rays over the walls see nothing
}

// SYSTEM.md §1: one 3D scan of Robbie's is "about 100,000 points" (240° at
// 0.36°, 9 s sweep). The default sensor (20 Hz: 180 lines of 667 beams) must
// give that after the invalid returns are dropped, not the ~220k of 40 Hz.
TEST(RobotRun, DefaultScanIsAboutHundredThousandPoints) {
  const RobotRun run(SimulationParams{}, 1);
  for (std::size_t i : {std::size_t{1}, std::size_t{6}}) {
    const std::size_t n = run.stop(i).cloud.size();
    EXPECT_GT(n, 90000u) << "stop " << i;
    EXPECT_LT(n, 125000u) << "stop " << i;
  }
}
