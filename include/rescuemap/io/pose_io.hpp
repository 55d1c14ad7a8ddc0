#pragma once
// Single poses and 3DTK registration logs.
//
// .pose  : 3DTK, two lines "x y z" (cm) and "θx θy θz" (degrees, R = Rx·Ry·Rz), in the
//          left-handed 3DTK frame; returned in ours (metres, right-handed).
// .frames: 3DTK, one line per registration step, 16 numbers of a column-major 4x4
//          matrix (3DTK frame, cm) and an AlgoType flag; read_pose() uses the last line.
// other  : text, either 16 numbers (4x4 row-major), 12 numbers (3x4 row-major [R|t]) or
//          6 numbers "x y z roll pitch yaw" (metres, radians, R = Rz·Ry·Rx), in our frame.
//          '#' starts a comment.

#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

#include "rescuemap/core/transform.hpp"

namespace rescuemap {

Transform read_pose(const std::filesystem::path&);
void write_pose_3dtk(const std::filesystem::path&, const Transform& T_ours);  // .pose

struct FramesEntry {
  Transform T_ours;
  int type;  // type = 3DTK AlgoType flag (0 INVALID, 1 ICP, 2 ICPINACTIVE, 3 LUM, 4 ELCH)
};
std::vector<FramesEntry> read_frames(const std::filesystem::path&);
void write_frames(const std::filesystem::path&, const std::vector<FramesEntry>&);  // one line per step

// In-memory parsers behind the readers (fuzzers, tests); `name` only names the input in errors.
Transform parse_pose_3dtk(std::string_view text, const std::string& name);
std::vector<FramesEntry> parse_frames(std::string_view text, const std::string& name);
Transform parse_pose_text(std::string_view text, const std::string& name);

}  // namespace rescuemap
