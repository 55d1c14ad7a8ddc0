#pragma once
// A pose as six plain numbers (metres, radians), for parameter structs and
// profiles: x, y, z and roll-pitch-yaw (REP 103, R = Rz(yaw)·Ry(pitch)·Rx(roll)).

#include "rescuemap/core/transform.hpp"

namespace rescuemap {

struct Pose6 {
  double x = 0.0, y = 0.0, z = 0.0;            // m
  double roll = 0.0, pitch = 0.0, yaw = 0.0;  // rad
};

Transform to_transform(const Pose6& p);
Pose6 pose6_from_transform(const Transform& T);

}  // namespace rescuemap
