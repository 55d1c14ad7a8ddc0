#pragma once
// Scan rejection heuristics (SYSTEM.md §6, thesis 4.4): a scan whose odometry
// jumps implausibly far from the previous scan, or whose share of corresponding
// points after ICP is too low, is not merged into the map. It keeps its
// odometry-based pose, is flagged with the reason, and the run goes on.

#include <optional>
#include <string>

#include "rescuemap/core/transform.hpp"

namespace rescuemap {

struct RejectionParams {
  double max_jump_translation = 5.0;   // m, odometry step between consecutive scans; [0.001, 1e6]
  double max_jump_rotation_deg = 60.0; // deg, odometry rotation between consecutive scans; [0.001, 180]
  double min_inlier_ratio = 0.30;      // correspondence share after ICP (inliers / scan points); [0, 1]
  // The bridge over a shortfall: when scan i fails the share test and the scan before it,
  // p = i - 1, was rejected for its share alone (its registration ran to a finite pose with
  // a share of at least bridge_min_inlier_ratio), scan i is registered against p at p's best
  // registered pose. A pair that passes min_inlier_ratio places scan i (and moves p's graph
  // node to that best pose); p itself stays out of the map. Without it one scan just under
  // the bound on a long step into new ground ends the run: the map stops where the robot
  // left it and every later scan lies beyond it (hannover1 with every fourth scan: 36 of 54
  // scans lost after one scan at a 29.998 % share; docs/mapping.md "The bridge").
  bool bridge = true;
  double bridge_min_inlier_ratio = 0.15;  // share p must have reached against the map; [0, 1]
  void validate() const;
};

// Whether a correspondence share passes min_inlier_ratio (check_inlier_ratio's test, without its message).
inline bool passes_inlier_ratio(double inlier_ratio, const RejectionParams& params) {
  return inlier_ratio >= params.min_inlier_ratio;
}

// The odometry step T_odom_prev⁻¹·T_odom_cur against the bounds: a reason
// ("odometry jump 7.2 m > 5 m"), or nullopt when plausible.
std::optional<std::string> check_odometry_jump(const Transform& T_odom_prev, const Transform& T_odom_cur,
                                               const RejectionParams& params);
// The correspondence share against min_inlier_ratio: a reason, or nullopt.
std::optional<std::string> check_inlier_ratio(double inlier_ratio, const RejectionParams& params);

}  // namespace rescuemap
