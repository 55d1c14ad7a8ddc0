#include "rescuemap/core/error.hpp"
#include "rescuemap/sim/odometry_model.hpp"
#include "rescuemap/sim/simulation_params.hpp"

namespace rescuemap {

void OdometryNoiseParams::validate() const {
  require_in_range("odometry.trans_bias", trans_bias, -0.5, 0.5);
  require_in_range("odometry.trans_noise", trans_noise, 0.0, 0.5);
  require_in_range("odometry.lateral_noise", lateral_noise, 0.0, 0.5);
  require_in_range("odometry.rot_noise", rot_noise, 0.0, 0.5);
  require_in_range("odometry.rot_noise_per_m_deg", rot_noise_per_m_deg, 0.0, 20.0);
  require_in_range("odometry.heading_drift_deg_per_m", heading_drift_deg_per_m, -20.0, 20.0);
  require_in_range("odometry.slip_probability", slip_probability, 0.0, 1.0);
  require_in_range("odometry.slip_probability_rough", slip_probability_rough, 0.0, 1.0);
  require_in_range("odometry.slip_trans_m", slip_trans_m, 0.0, 2.0);
  require_in_range("odometry.slip_yaw_deg", slip_yaw_deg, 0.0, 45.0);
  require_in_range("odometry.imu_sigma_deg", imu_sigma_deg, 0.0, 10.0);
}

void PathParams::validate() const {
  require_in_range("path.stop_spacing_m", stop_spacing_m, 0.1, 10.0);
  require_in_range("path.loops", loops, 0.0, 20.0);
  require_in_range("path.laps", laps, 1, 50);
  require_in_range("path.lateral_jitter_m", lateral_jitter_m, 0.0, 0.2);
  require_in_range("path.yaw_jitter_deg", yaw_jitter_deg, 0.0, 45.0);
  require_in_range("path.speed_mps", speed_mps, 0.01, 10.0);
  require_in_range("path.settle_s", settle_s, 0.0, 60.0);
  require_in_range("path.footprint_half_length", footprint_half_length, 0.05, 1.0);
  require_in_range("path.footprint_half_width", footprint_half_width, 0.05, 1.0);
}

void SimulationParams::validate() const {
  arena.validate();
  sensor.validate();
  path.validate();
  odometry.validate();
  require_in_range("threads", threads, 1, 256);
}

}  // namespace rescuemap
