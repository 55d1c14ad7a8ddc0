#pragma once
// Trajectories: a sequence of poses T_world_sensor in our frame (metres).
//
// TUM    : "stamp tx ty tz qx qy qz qw" per line (seconds, metres, Hamilton quaternion), '#' comments.
// KITTI  : 12 numbers per line, the 3x4 row-major [R|t] of T_world_cam; stamps become 0, 1, 2, ...
// bun.conf (Stanford): "bmesh FILE tx ty tz q0 q1 q2 q3" lines (the "camera" line is ignored).
//          The quaternion must be conjugated (see ../shared/data/README.md): p_common = Rᵀ·p + t
//          with R = R(x=q0, y=q1, z=q2, w=q3). names = FILE as written (with its extension), stamps 0, 1, 2, ...
// The kind is detected from the content (bmesh/camera lines, else 8 or 12 numbers per line).

#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

#include "rescuemap/core/transform.hpp"

namespace rescuemap {

struct Trajectory {
  std::vector<double> stamps;
  std::vector<Transform> poses;
  std::vector<std::string> names;  // empty, or one per pose (bun.conf: scan names)
  std::size_t size() const { return poses.size(); }
};

enum class TrajectoryFormat { kTum, kKitti, kBunConf };

Trajectory read_trajectory(const std::filesystem::path&);  // TUM, KITTI poses, or Stanford bun.conf (detected)
void write_tum(const std::filesystem::path&, const Trajectory&);
void write_kitti(const std::filesystem::path&, const Trajectory&);
void write_bun_conf(const std::filesystem::path&, const Trajectory&);  // names required

// In-memory parser (fuzzers, tests). `format` receives the detected kind if not null.
Trajectory parse_trajectory(std::string_view text, const std::string& name, TrajectoryFormat* format = nullptr);

}  // namespace rescuemap
