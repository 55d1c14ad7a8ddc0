#pragma once
// Raw logs: what the robot recorded before 3D assembly (2D scans, tilt
// actuator readings, odometry and IMU per stop): the input of the thesis's
// mapping3DPlayback profile. `rescuemap map` accepts such a file and assembles
// the 3D scans itself; `rescuemap simulate` writes one (raw.rmlog).
//
// Format, version 1 (binary, little-endian, documented in docs/simulator.md):
//   file := "RMRAWLOG" (8 bytes)  u32 version (= 1)  stop*          (stops until end of file)
//   stop := "STOP"  i32 index  f64 stamp
//           f64 odom_x  f64 odom_y  f64 odom_yaw  f64 imu_roll  f64 imu_pitch      (m, rad)
//           f64 angle_min  f64 angle_increment  f64 time_increment  f64 range_min  f64 range_max
//           u32 num_beams                                                          (rad, s, m)
//           f64 × 6 tilt_in_robot (x y z roll pitch yaw)  f64 × 6 scanner_in_tilt  (m, rad)
//           f64 actuator_latency_s
//           u8 range_encoding (0: u16 counts of range_unit, 1: f32 metres)  f64 range_unit (m)
//           u32 num_tilt   num_tilt × (f64 stamp, f64 angle)                      (s, rad)
//           u32 num_scans  num_scans × (f64 stamp, num_beams × range)
// A reading of 0 (or outside [range_min, range_max]) is invalid: no return.
// Malformed files throw ParseError with the byte offset of the offending field.

#include <filesystem>
#include <span>
#include <string>
#include <vector>

#include "rescuemap/core/point_cloud.hpp"
#include "rescuemap/core/transform.hpp"
#include "rescuemap/sensor/raw_stop.hpp"

namespace rescuemap {

inline constexpr std::uint32_t kRawLogVersion = 1;

std::vector<RawStop> read_raw_log(const std::filesystem::path& path);
std::vector<RawStop> parse_raw_log(std::span<const char> bytes, const std::string& name);  // fuzzers, tests
// True if the file starts with the raw log magic (for commands that accept several kinds of input).
bool is_raw_log(const std::filesystem::path& path);

// Temp file + rename. Ranges go out as u16 millimetre counts when every reading
// of a stop is an exact multiple of range_unit (the simulator quantises to it),
// else as f32 metres; either way they read back bit-exact.
void write_raw_log(const std::filesystem::path& path, std::span<const RawStop> stops, double range_unit = 0.001);
std::string serialize_raw_log(std::span<const RawStop> stops, double range_unit = 0.001);

// One stop after 3D assembly: what a mapper needs.
struct AssembledStop {
  int index = 0;
  double stamp = 0.0;
  PointCloud cloud;                           // robot frame, metres
  Transform T_odom_robot = Transform::Identity();  // odometry x, y, yaw + IMU roll, pitch, z = 0
  std::size_t invalid = 0;                    // readings dropped (no return)
};
std::vector<AssembledStop> assemble_raw_log(std::span<const RawStop> stops);
std::vector<AssembledStop> read_raw_log_assembled(const std::filesystem::path& path);

}  // namespace rescuemap
