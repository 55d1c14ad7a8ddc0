#pragma once
// The schemas of the sensor layer's parameter structs (rescuemap/config/schema.hpp):
// the 2D laser scanner, the tilt actuator and the mount, with their ranges. Their
// validate() (src/sensor/) checks through these and keeps only the cross-field rules
// (range_max above range_min, the sweep going forward); the simulator's profile
// (rescuemap/sim/simulation_schema.hpp) nests them under scanner:, tilt:, mount:.
// Mount angles are degrees in the file (roll_deg, pitch_deg, yaw_deg), radians in Pose6.

#include <string>

#include "rescuemap/config/schema.hpp"
#include "rescuemap/core/error.hpp"
#include "rescuemap/core/units.hpp"
#include "rescuemap/sensor/laser_scanner.hpp"
#include "rescuemap/sensor/mount.hpp"
#include "rescuemap/sensor/pose6.hpp"
#include "rescuemap/sensor/tilt_actuator.hpp"

namespace rescuemap {

inline const config::Schema<Pose6>& pose6_schema() {
  using config::Range;
  static const config::Schema<Pose6> s = [] {
    config::Schema<Pose6> x;
    x.num("x", &Pose6::x, "m", Range::closed(-2, 2), "offset along x")
        .num("y", &Pose6::y, "m", Range::closed(-2, 2), "offset along y")
        .num("z", &Pose6::z, "m", Range::closed(-2, 2), "offset along z")
        .num("roll_deg", &Pose6::roll, "deg", Range::closed(-180, 180), "rotation about x", kDeg)
        .num("pitch_deg", &Pose6::pitch, "deg", Range::closed(-90, 90), "rotation about y", kDeg)
        .num("yaw_deg", &Pose6::yaw, "deg", Range::closed(-180, 180), "rotation about z", kDeg);
    return x;
  }();
  return s;
}

inline const config::Schema<LaserScannerParams>& laser_scanner_schema() {
  using config::Range;
  using L = LaserScannerParams;
  static const config::Schema<LaserScannerParams> s = [] {
    config::Schema<LaserScannerParams> l;
    l.num("fov_deg", &L::fov_deg, "deg", Range::closed(1, 360), "total field of view, centred on the scanner's x axis")
        .num("step_deg", &L::step_deg, "deg", Range::closed(0.01, 10), "angular resolution")
        .num("range_min", &L::range_min, "m", Range::closed(0, 10), "shortest reading")
        .num("range_max", &L::range_max, "m", Range::closed(1e-3, 100), "longest reading")
        .num("scan_rate_hz", &L::scan_rate_hz, "Hz", Range::closed(0.1, 1000), "2D scans per second")
        .num("mirror_fraction", &L::mirror_fraction, "", Range::closed(0, 1), "part of a mirror turn spent measuring the FOV")
        .num("noise_sigma_near", &L::noise_sigma_near, "m", Range::closed(0, 1), "range noise sigma up to noise_near_limit")
        .num("noise_near_limit", &L::noise_near_limit, "m", Range::closed(0, 100), "end of the near noise zone")
        .num("noise_relative_far", &L::noise_relative_far, "", Range::closed(0, 0.5),
             "sigma as a fraction of the range beyond noise_near_limit")
        .num("range_resolution", &L::range_resolution, "m", Range::closed(0, 0.1), "readings are quantised to this; 0 = off")
        .num("dropout_probability", &L::dropout_probability, "", Range::closed(0, 1),
             "chance that a beam with a target reports no return")
        .enumeration_fn(
            "no_return", &L::no_return, {NoReturn::kZero, NoReturn::kAboveMax},
            [](NoReturn n) { return std::string(n == NoReturn::kZero ? "zero" : "above_max"); },
            [](const std::string& n) {
              if (n == "zero") return NoReturn::kZero;
              if (n == "above_max") return NoReturn::kAboveMax;
              throw InvalidArgument("must be zero or above_max, not '" + n + "'");
            },
            "what a beam without return reads: 0 (Hokuyo) or range_max + 1 m (SICK)")
        .boolean("noise", &L::noise, "false: exact ranges, dropouts off too");
    return l;
  }();
  return s;
}

inline const config::Schema<TiltActuatorParams>& tilt_actuator_schema() {
  using config::Range;
  using T = TiltActuatorParams;
  static const config::Schema<TiltActuatorParams> s = [] {
    config::Schema<TiltActuatorParams> t;
    t.num("start_deg", &T::start_deg, "deg", Range::closed(-90, 90), "tilted back (scanner looking up)")
        .num("end_deg", &T::end_deg, "deg", Range::closed(-90, 90), "tilted forward (looking down)")
        .num("sweep_time_s", &T::sweep_time_s, "s", Range::closed(0.05, 120), "duration of the uniform sweep")
        .num("sample_rate_hz", &T::sample_rate_hz, "Hz", Range::closed(1, 10000), "angle readings per second")
        .num("angle_noise_deg", &T::angle_noise_deg, "deg", Range::closed(0, 5), "sigma of each reading")
        .num("latency_s", &T::latency_s, "s", Range::closed(0, 1), "reading stamped t is the angle at t - latency_s")
        .num("resolution_deg", &T::resolution_deg, "deg", Range::closed(0, 5), "readings quantised to this (RX-10: 0.29); 0 = off")
        .boolean("noise", &T::noise, "false: exact readings (latency still applies)");
    return t;
  }();
  return s;
}

inline const config::Schema<MountParams>& mount_schema() {
  static const config::Schema<MountParams> s = [] {
    config::Schema<MountParams> m;
    m.nest("tilt_in_robot.", &MountParams::tilt_in_robot, pose6_schema(), "T_robot_tilt")
        .nest("scanner_in_tilt.", &MountParams::scanner_in_tilt, pose6_schema(), "T_tilt_scanner");
    return m;
  }();
  return s;
}

}  // namespace rescuemap
