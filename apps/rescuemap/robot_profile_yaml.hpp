#pragma once
// Robot profiles for `rescuemap terrain --robot` and `serve --robot`
// (profiles/robot-*.yaml): the keys of robot_profile_schema() (terrain_schema.hpp),
// at the top level or under `robot:`. Every key is optional (defaults live in the
// struct); unknown keys, malformed and out-of-range values are ParseErrors naming
// the file, the line and the allowed range; a clearance not below the height is an
// InvalidArgument naming the file.

#include <filesystem>
#include <string>

#include "rescuemap/terrain/robot_profile.hpp"

namespace rescuemap::app {

RobotProfile parse_robot_profile(const std::string& text, const std::string& name);
RobotProfile load_robot_profile(const std::filesystem::path& path);

}  // namespace rescuemap::app
