#pragma once
// A simulated robot run: stops along the arena loop, a 3D scan at each, ground
// truth and noisy odometry. Pinned API (the live server streams from it).

#include <cstddef>
#include <cstdint>
#include <memory>
#include <vector>

#include "rescuemap/core/point_cloud.hpp"
#include "rescuemap/core/transform.hpp"
#include "rescuemap/sensor/raw_stop.hpp"
#include "rescuemap/sim/arena.hpp"
#include "rescuemap/sim/simulation_params.hpp"

namespace rescuemap {

struct SimulatedStop {
  int index = 0;
  double stamp = 0.0;           // s, start of the stop's sweep
  PointCloud cloud;             // 3D scan in the robot frame, metres
  Transform T_world_robot_true = Transform::Identity();  // ground truth
  Transform T_odom_robot = Transform::Identity();        // noisy odometry guess (z = 0, IMU roll/pitch)
};

class RobotRun {
 public:
  RobotRun(SimulationParams params, std::uint64_t seed);  // validates params; builds arena and path

  std::size_t num_stops() const { return stops_.size(); }
  // Deterministic (same params + seed -> same stop); const and thread-safe.
  SimulatedStop stop(std::size_t i) const;
  // The stop as the robot recorded it (2D scans, actuator readings, odometry, IMU).
  RawStop raw_stop(std::size_t i) const;

  const Arena& arena() const { return *arena_; }
  const SimulationParams& params() const { return params_; }
  std::uint64_t seed() const { return seed_; }
  const Transform& true_pose(std::size_t i) const { return stops_.at(i).truth; }
  Transform odometry_pose(std::size_t i) const;
  double stamp(std::size_t i) const { return stops_.at(i).stamp; }
  // Number of steps with a slip event (for tests and reports).
  std::size_t slip_events() const { return slip_events_; }

 private:
  struct StopPlan {
    double stamp = 0.0;
    Transform truth = Transform::Identity();
    Odometry2D odometry;
    ImuAttitude imu;
  };
  SimulationParams params_;
  std::uint64_t seed_;
  std::shared_ptr<const Arena> arena_;
  std::vector<StopPlan> stops_;
  std::size_t slip_events_ = 0;
};

}  // namespace rescuemap
