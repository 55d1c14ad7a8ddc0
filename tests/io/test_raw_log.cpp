// Raw log (io/raw_log.hpp): round trip bit-exact, clear ParseErrors with byte offsets.

#include <filesystem>
#include <cstring>
#include <fstream>
#include <limits>

#include <gtest/gtest.h>

#include "rescuemap/core/error.hpp"
#include "rescuemap/io/raw_log.hpp"

using namespace rescuemap;

namespace {

RawStop make_stop(int index, bool millimetres) {
  RawStop s;
  s.index = index;
  s.stamp = 12.5 * index;
  s.odometry = Odometry2D{1.0 + index, -2.0, 0.3};
  s.imu = ImuAttitude{0.01, -0.02};
  s.geometry.angle_min = -1.0;
  s.geometry.angle_increment = 0.5;
  s.geometry.time_increment = 1e-4;
  s.geometry.range_min = 0.02;
  s.geometry.range_max = 5.6;
  s.geometry.num_beams = 5;
  s.mount.tilt_in_robot = Pose6{0.1, 0.0, 0.4, 0.0, 0.01, 0.0};
  s.actuator_latency_s = 0.01;
  s.tilt = {{s.stamp, -0.5}, {s.stamp + 0.1, 0.0}, {s.stamp + 0.2, 0.5}};
  for (int k = 0; k < 3; ++k) {
    Scan2D scan;
    scan.stamp = s.stamp + 0.025 * k;
    for (int j = 0; j < 5; ++j)
      scan.ranges.push_back(millimetres ? static_cast<float>(static_cast<double>(1000 + 7 * j + k) * 0.001)
                                        : 1.0f + 0.0001234f * static_cast<float>(j + k));
    scan.ranges[0] = 0.0f;  // no return
    s.scans.push_back(scan);
  }
  return s;
}

void expect_equal(const RawStop& a, const RawStop& b) {
  EXPECT_EQ(a.index, b.index);
  EXPECT_EQ(a.stamp, b.stamp);
  EXPECT_EQ(a.odometry.x, b.odometry.x);
  EXPECT_EQ(a.odometry.yaw, b.odometry.yaw);
  EXPECT_EQ(a.imu.pitch, b.imu.pitch);
  EXPECT_EQ(a.geometry.num_beams, b.geometry.num_beams);
  EXPECT_EQ(a.geometry.time_increment, b.geometry.time_increment);
  EXPECT_EQ(a.mount.tilt_in_robot.pitch, b.mount.tilt_in_robot.pitch);
  EXPECT_EQ(a.actuator_latency_s, b.actuator_latency_s);
  ASSERT_EQ(a.tilt.size(), b.tilt.size());
  for (std::size_t i = 0; i < a.tilt.size(); ++i) EXPECT_EQ(a.tilt[i].angle, b.tilt[i].angle);
  ASSERT_EQ(a.scans.size(), b.scans.size());
  for (std::size_t k = 0; k < a.scans.size(); ++k) {
    EXPECT_EQ(a.scans[k].stamp, b.scans[k].stamp);
    EXPECT_EQ(a.scans[k].ranges, b.scans[k].ranges);
  }
}

std::vector<RawStop> parse(const std::string& bytes) {
  return parse_raw_log(std::span<const char>(bytes.data(), bytes.size()), "log.rmlog");
}

std::size_t error_offset(const std::string& bytes) {
  try {
    parse(bytes);
  } catch (const ParseError& e) {
    EXPECT_EQ(e.where(), ParseError::Where::kByte);
    EXPECT_EQ(e.file(), "log.rmlog");
    return e.position();
  }
  ADD_FAILURE() << "no ParseError";
  return 0;
}

}  // namespace

TEST(RawLog, RoundTripBitExactInBothRangeEncodings) {
  const std::vector<RawStop> stops = {make_stop(0, true), make_stop(1, false)};
  const std::string bytes = serialize_raw_log(stops);
  const auto back = parse(bytes);
  ASSERT_EQ(back.size(), 2u);
  expect_equal(stops[0], back[0]);
  expect_equal(stops[1], back[1]);
  // The millimetre stop is stored as u16 counts: 2 bytes per range, not 4.
  const std::string mm_only = serialize_raw_log(std::vector<RawStop>{make_stop(0, true)});
  const std::string f32_only = serialize_raw_log(std::vector<RawStop>{make_stop(0, false)});
  EXPECT_EQ(f32_only.size() - mm_only.size(), 3u * 5u * 2u);
}

TEST(RawLog, FileRoundTripAndAssembly) {
  const auto path = std::filesystem::temp_directory_path() / "rescuemap_test_raw_log.rmlog";
  const std::vector<RawStop> stops = {make_stop(0, true), make_stop(1, true)};
  write_raw_log(path, stops);
  EXPECT_TRUE(is_raw_log(path));
  const auto back = read_raw_log(path);
  ASSERT_EQ(back.size(), 2u);
  expect_equal(stops[1], back[1]);
  const auto assembled = read_raw_log_assembled(path);
  ASSERT_EQ(assembled.size(), 2u);
  EXPECT_EQ(assembled[0].cloud.size(), 3u * 4u);  // beam 0 of each scan is a no return
  EXPECT_EQ(assembled[0].invalid, 3u);
  EXPECT_NEAR(assembled[1].T_odom_robot.translation().x(), 2.0, 1e-12);
  EXPECT_EQ(assembled[1].T_odom_robot.translation().z(), 0.0);
  std::filesystem::remove(path);
  EXPECT_FALSE(is_raw_log(path));
}

TEST(RawLog, ParseErrorsNameTheByteOffset) {
  const std::string good = serialize_raw_log(std::vector<RawStop>{make_stop(0, true)});
  std::string bad = good;
  bad[0] = 'X';
  EXPECT_EQ(error_offset(bad), 0u);
  bad = good;
  bad[8] = 2;  // version 2
  EXPECT_EQ(error_offset(bad), 8u);
  bad = good;
  bad[12] = 'X';  // stop tag
  EXPECT_EQ(error_offset(bad), 12u);
  // Truncated anywhere inside the stop: the error points at or before the cut.
  for (std::size_t cut : {good.size() - 1, good.size() - 20, std::size_t{40}, std::size_t{13}}) {
    const std::size_t off = error_offset(good.substr(0, cut));
    EXPECT_LE(off, cut);
    EXPECT_GE(off, 12u);
  }
  // num_beams = 0 at its known offset: 12 tag + 4 index + 8 stamp + 5*8 odometry/IMU + 5*8 geometry.
  const std::size_t nb_at = 12 + 4 + 4 + 8 + 40 + 40;
  bad = good;
  for (int i = 0; i < 4; ++i) bad[nb_at + static_cast<std::size_t>(i)] = 0;
  EXPECT_EQ(error_offset(bad), nb_at);
  // A NaN stamp.
  bad = good;
  const double nan = std::numeric_limits<double>::quiet_NaN();
  std::memcpy(bad.data() + 20, &nan, 8);
  EXPECT_EQ(error_offset(bad), 20u);
  // Files that are not raw logs at all.
  EXPECT_EQ(error_offset("RMRA"), 0u);
  EXPECT_THROW(read_raw_log("/nonexistent/raw.rmlog"), ParseError);
}

TEST(RawLog, WriterRefusesInconsistentStops) {
  RawStop s = make_stop(0, true);
  s.scans[1].ranges.pop_back();
  EXPECT_THROW(serialize_raw_log(std::vector<RawStop>{s}), InvalidArgument);
}
