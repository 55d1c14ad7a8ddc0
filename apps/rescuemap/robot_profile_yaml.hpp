#pragma once
// Robot profiles for `rescuemap terrain --robot` (profiles/robot-*.yaml): the
// RobotProfile fields as keys, at the top level or under `robot:`. Every key
// is optional (defaults live in the struct); unknown keys and malformed values
// are ParseErrors naming the file and line; out-of-range values are
// InvalidArguments naming the field and its allowed range.

#include <filesystem>
#include <string>

#include "rescuemap/terrain/robot_profile.hpp"

namespace rescuemap::app {

RobotProfile parse_robot_profile(const std::string& text, const std::string& name);
RobotProfile load_robot_profile(const std::filesystem::path& path);

}  // namespace rescuemap::app
