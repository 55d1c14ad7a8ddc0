#pragma once
// A multi-ring spinning LiDAR (Velodyne HDL-32E-like by default): `rings`
// beams at fixed elevations, evenly spaced between elevation_min_deg and
// elevation_max_deg, fired together every azimuth_step_deg over one turn.
// Sensor frame: x forward, y left, z up (right-handed); azimuth from +x,
// counter-clockwise seen from above; elevation positive upwards.
// The sensor model: Gaussian range noise, a dropout probability, and — as real
// drivers write them — beams without a return kept as invalid points at
// exactly (0, 0, 0) when keep_invalid is set (the duplicates the kd-tree must
// survive).

#include <cstddef>

#include <Eigen/Core>

namespace rescuemap {

struct SpinningLidarParams {
  int rings = 32;                     // [1, 256]
  double elevation_min_deg = -30.67;  // lowest ring (HDL-32E)
  double elevation_max_deg = 10.67;   // highest ring
  double azimuth_step_deg = 0.2;      // (0, 10], between firings (1800 per turn)
  double range_min = 0.5;             // m, closer returns are invalid
  double range_max = 80.0;            // m
  double range_noise_sigma = 0.02;    // m, Gaussian
  double dropout_probability = 0.0;   // chance that a beam with a target reports no return, [0, 1]
  bool keep_invalid = true;           // beams without a return become (0, 0, 0); false: dropped
  bool noise = true;                  // false: exact ranges and no dropouts (tests)

  void validate() const;  // throws InvalidArgument naming the field and its range
  std::size_t beams_per_turn() const;
  // Unit direction of ring r at firing a, in the sensor frame.
  Eigen::Vector3d direction(int ring, std::size_t firing) const;
};

}  // namespace rescuemap
