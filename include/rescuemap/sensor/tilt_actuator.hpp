#pragma once
// The tilt actuator (Dynamixel RX-10 on Robbie, SYSTEM.md §1): for a 3D scan it
// tilts the scanner back to start_deg, then forward at uniform speed to end_deg
// over sweep_time_s while 2D scans are recorded. Tilt is a rotation about the
// tilt frame's y axis; positive tilts the scanner's x axis down (REP 103 pitch),
// so "back" (looking up) is negative.
//
// The actuator reports its angle at sample_rate_hz with noise and a latency: a
// reading stamped t describes the angle at t - latency_s.

#include <cstdint>
#include <vector>

namespace rescuemap {

class Rng;

struct ActuatorSample {
  double stamp = 0.0;  // s, when the reading arrived
  double angle = 0.0;  // rad, tilt as reported
};

struct TiltActuatorParams {
  double start_deg = -45.0;     // tilted back (scanner looking up)
  double end_deg = 45.0;        // tilted forward (looking down)
  double sweep_time_s = 9.0;    // duration of the uniform sweep
  double sample_rate_hz = 50.0; // angle readings per second
  double angle_noise_deg = 0.05;  // sigma of each reading
  double latency_s = 0.01;      // reading stamped t is the angle at t - latency_s
  double resolution_deg = 0.0;  // readings quantised to this (RX-10: 0.29); 0 = off
  bool noise = true;            // false: exact readings (latency still applies)

  void validate() const;
  // True angle (rad) at time `t` after the sweep started: start before 0, end after sweep_time_s.
  double true_angle(double t) const;
  // The readings covering the sweep that starts at t0 (a few before and after).
  std::vector<ActuatorSample> readings(double t0, Rng& rng) const;
};

}  // namespace rescuemap
