#include <cmath>
#include <numbers>

#include <gtest/gtest.h>

#include "rescuemap/core/error.hpp"
#include "rescuemap/sensor/laser_scanner.hpp"
#include "rescuemap/sensor/mount.hpp"
#include "rescuemap/sensor/nodding_scanner.hpp"
#include "rescuemap/sensor/rng.hpp"
#include "rescuemap/sensor/tilt_actuator.hpp"
#include "rescuemap/core/units.hpp"

using namespace rescuemap;

namespace {

double sample_sigma(const LaserScannerParams& p, double r, int n, Rng& rng) {
  double s = 0, s2 = 0;
  int k = 0;
  for (int i = 0; i < n; ++i) {
    const float m = p.measure(r, rng);
    if (!p.geometry().valid(m)) continue;
    s += m - r;
    s2 += (m - r) * (m - r);
    ++k;
  }
  const double mean = s / k;
  return std::sqrt(s2 / k - mean * mean);
}
}  // namespace

TEST(LaserScanner, HokuyoGeometry) {
  const ScanGeometry g = LaserScannerParams{}.geometry();
  EXPECT_EQ(g.num_beams, 667u);  // 240° / 0.36° = 666.7 -> 666 intervals, centred
  EXPECT_NEAR(g.beam_angle(0), -g.beam_angle(g.num_beams - 1), 1e-12);
  EXPECT_NEAR(g.angle_increment, 0.36 * kDeg, 1e-12);
  EXPECT_NEAR(g.beam_angle(g.num_beams - 1) - g.beam_angle(0), 666 * 0.36 * kDeg, 1e-9);
  // A 20 Hz mirror spends 2/3 of its 50 ms turn on the 240° field of view.
  EXPECT_NEAR(g.time_increment * 666, 0.050 * 2.0 / 3.0, 1e-12);
  EXPECT_DOUBLE_EQ(g.range_min, 0.02);
  EXPECT_DOUBLE_EQ(g.range_max, 5.6);
}

TEST(LaserScanner, NoiseIsOneCentimetreNearAndOnePercentFar) {
  LaserScannerParams p;
  p.range_resolution = 0.0;
  p.dropout_probability = 0.0;
  Rng rng(7);
  EXPECT_NEAR(sample_sigma(p, 0.5, 20000, rng), 0.01, 0.0005);
  EXPECT_NEAR(sample_sigma(p, 4.0, 20000, rng), 0.04, 0.002);
  EXPECT_DOUBLE_EQ(p.range_sigma(1.0), 0.01);
  EXPECT_DOUBLE_EQ(p.range_sigma(3.0), 0.03);
}

TEST(LaserScanner, NoReturnCodesDropoutsAndQuantisation) {
  LaserScannerParams p;
  p.dropout_probability = 0.1;
  Rng rng(3);
  EXPECT_EQ(p.measure(std::numeric_limits<double>::infinity(), rng), 0.0f);
  EXPECT_EQ(p.measure(7.0, rng), 0.0f);
  int dropped = 0;
  for (int i = 0; i < 20000; ++i) {
    const float m = p.measure(2.0, rng);
    if (m == 0.0f) {
      ++dropped;
      continue;
    }
    const double mm = static_cast<double>(m) * 1000.0;
    ASSERT_NEAR(mm, std::round(mm), 1e-3);  // millimetre readings
  }
  EXPECT_NEAR(dropped / 20000.0, 0.1, 0.01);
  p.no_return = NoReturn::kAboveMax;
  EXPECT_FLOAT_EQ(p.measure(9.0, rng), 6.6f);
  EXPECT_FALSE(p.geometry().valid(6.6f));
  LaserScannerParams exact;
  exact.noise = false;
  exact.range_resolution = 0;
  EXPECT_FLOAT_EQ(exact.measure(1.2345, rng), 1.2345f);
}

TEST(LaserScanner, ValidateNamesFieldAndRange) {
  LaserScannerParams p;
  p.step_deg = 0;
  try {
    p.validate();
    FAIL();
  } catch (const InvalidArgument& e) {
    EXPECT_NE(std::string(e.what()).find("scanner.step_deg"), std::string::npos);
    EXPECT_NE(std::string(e.what()).find("[0.01, 10]"), std::string::npos);
  }
  TiltActuatorParams t;
  t.end_deg = t.start_deg;
  EXPECT_THROW(t.validate(), InvalidArgument);
  MountParams m;
  m.tilt_in_robot.z = 5;
  EXPECT_THROW(m.validate(), InvalidArgument);
}

TEST(TiltActuator, SweepAndReadingsWithLatency) {
  TiltActuatorParams t;
  t.noise = false;
  EXPECT_NEAR(t.true_angle(-1.0), -45 * kDeg, 1e-12);
  EXPECT_NEAR(t.true_angle(4.5), 0.0, 1e-12);
  EXPECT_NEAR(t.true_angle(100.0), 45 * kDeg, 1e-12);
  Rng rng(1);
  const auto r = t.readings(10.0, rng);
  ASSERT_GT(r.size(), 450u);  // 50 Hz over 9 s
  for (const auto& s : r) ASSERT_NEAR(s.angle, t.true_angle(s.stamp - t.latency_s - 10.0), 1e-12);
  EXPECT_LT(r.front().stamp, 10.0);
  EXPECT_GT(r.back().stamp, 19.0 + t.latency_s);
  t.noise = true;
  t.angle_noise_deg = 0.5;
  double s2 = 0;
  const auto n = t.readings(10.0, rng);
  for (const auto& s : n) s2 += std::pow(s.angle - t.true_angle(s.stamp - t.latency_s - 10.0), 2);
  EXPECT_NEAR(std::sqrt(s2 / static_cast<double>(n.size())) / kDeg, 0.5, 0.08);
}

TEST(NoddingScanner, ScansCoverTheSweep) {
  NoddingScannerParams p;
  const auto st = p.scan_stamps(5.0);
  EXPECT_EQ(st.size(), 180u);  // 20 Hz for 9 s: 180 lines x 667 beams = 120,060 beams per 3D scan
  EXPECT_DOUBLE_EQ(st.front(), 5.0);
  EXPECT_NEAR(st[1] - st[0], 0.050, 1e-12);
}

TEST(Mount, ScannerPoseFollowsTilt) {
  MountParams m;
  m.tilt_in_robot = Pose6{0.1, 0, 0.4, 0, 0, 0};
  m.scanner_in_tilt = Pose6{0, 0, 0.05, 0, 0, 0};
  // Tilted forward 90°, the scanner (5 cm above the axis) moves 5 cm forward.
  const Transform T = m.T_robot_scanner(std::numbers::pi / 2);
  EXPECT_NEAR(T.translation().x(), 0.15, 1e-12);
  EXPECT_NEAR(T.translation().z(), 0.4, 1e-12);
  EXPECT_NEAR((T.linear() * Eigen::Vector3d::UnitX()).z(), -1.0, 1e-12);  // looking down
}

TEST(Rng, DeterministicAndPortableStreams) {
  Rng a = Rng::derived(42, 1, 2), b = Rng::derived(42, 1, 2), c = Rng::derived(42, 1, 3);
  for (int i = 0; i < 100; ++i) {
    const auto x = a.next_u64();
    EXPECT_EQ(x, b.next_u64());
    EXPECT_NE(x, c.next_u64());
  }
  // SplitMix64 reference value (seed 0, first output) pins the generator.
  Rng z(0);
  EXPECT_EQ(z.next_u64(), 0xe220a8397b1dcdafULL);
  Rng n(5);
  double s = 0, s2 = 0;
  for (int i = 0; i < 100000; ++i) {
    const double v = n.normal();
    s += v;
    s2 += v * v;
  }
  EXPECT_NEAR(s / 1e5, 0.0, 0.02);
  EXPECT_NEAR(s2 / 1e5, 1.0, 0.02);
}
