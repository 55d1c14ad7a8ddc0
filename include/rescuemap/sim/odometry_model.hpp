#pragma once
// Wheel odometry and IMU error model. Per step between two stops the true
// planar motion (dx, dy, dyaw in the earlier robot frame) is corrupted by:
//   distance scale error  N(bias, trans_noise)·d        (slip proportional to distance)
//   lateral error         N(0, lateral_noise)·d
//   heading error         N(0, rot_noise)·|dyaw| + N(0, rot_noise_per_m)·d + drift·d
//   slip events           with slip_probability (slip_probability_rough on ramps,
//                         stepfield, stairs): extra distance U(0.3, 1)·slip_trans_m
//                         (the wheels spin, odometry over-reads) and heading ±U(0.3, 1)·slip_yaw_deg
// and integrated. The IMU reports roll and pitch with noise; z is reported 0.

#include <cstdint>

namespace rescuemap {

struct OdometryNoiseParams {
  bool enabled = true;                  // false: odometry = planar truth, IMU exact
  double trans_bias = 0.02;             // systematic distance over-read, fraction of distance
  double trans_noise = 0.03;            // sigma, fraction of distance
  double lateral_noise = 0.01;          // sigma, m per m driven
  double rot_noise = 0.03;              // sigma, rad per rad turned
  double rot_noise_per_m_deg = 0.3;     // sigma, deg per m driven
  double heading_drift_deg_per_m = 0.6; // systematic, deg per m driven
  double slip_probability = 0.03;       // per step on flat floor
  double slip_probability_rough = 0.4;  // per step touching a rough zone
  double slip_trans_m = 0.12;           // m, largest extra distance of a slip event
  double slip_yaw_deg = 4.0;            // deg, largest heading error of a slip event
  double imu_sigma_deg = 0.15;          // roll/pitch noise

  void validate() const;
};

}  // namespace rescuemap
