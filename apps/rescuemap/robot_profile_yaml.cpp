#include "robot_profile_yaml.hpp"

#include <utility>

#include <yaml-cpp/yaml.h>

#include "rescuemap/config/yaml.hpp"
#include "rescuemap/core/error.hpp"
#include "rescuemap/io/input_file.hpp"
#include "rescuemap/terrain/terrain_schema.hpp"

namespace rescuemap::app {

namespace robot_yaml {  // named, not anonymous: the CLI is a unity build

[[noreturn]] void fail(const std::string& name, const YAML::Mark& mark, const std::string& what) {
  throw ParseError(name, ParseError::Where::kLine, static_cast<std::size_t>(mark.line + 1), what);
}

}  // namespace robot_yaml

RobotProfile parse_robot_profile(const std::string& text, const std::string& name) {
  using robot_yaml::fail;
  YAML::Node root;
  try {
    root = YAML::Load(text);
  } catch (const YAML::ParserException& e) {
    fail(name, e.mark, e.msg);
  }
  RobotProfile r;
  if (root.IsNull()) return r;
  if (!root.IsMap()) fail(name, root.Mark(), "the robot profile must be a mapping of keys to values");
  YAML::Node node = root;
  if (root["robot"]) {
    if (root.size() != 1) fail(name, root.Mark(), "a profile with a 'robot' section must have nothing else");
    node = root["robot"];
    if (!node.IsMap()) fail(name, node.Mark(), "'robot' must be a mapping of keys to values");
  }
  // The keys, their types and ranges are the schema's (terrain_schema.hpp): unknown keys are
  // refused with the known ones, values out of range with the range, each at its line.
  config::ReadOptions opt;
  opt.display_prefix = "robot.";
  config::read_yaml(robot_profile_schema(), node, r, name, opt);
  try {
    r.validate();
  } catch (const InvalidArgument& e) {
    throw InvalidArgument(name + ": " + e.what());
  }
  return r;
}

RobotProfile load_robot_profile(const std::filesystem::path& path) {
  // read_input_file: a clear error for a missing file, a directory or a FIFO (never a hang).
  return parse_robot_profile(read_input_file(path), path.string());
}

}  // namespace rescuemap::app
