#include "sim_profile.hpp"

#include <fstream>
#include <sstream>
#include <variant>
#include <vector>

#include <fmt/core.h>
#include <yaml-cpp/yaml.h>

#include "rescuemap/core/error.hpp"
#include "rescuemap/io/input_file.hpp"
#include "rescuemap/io/io_error.hpp"
#include "rescuemap/core/units.hpp"

namespace rescuemap::app {

namespace {


struct Field {
  std::string path;  // dotted, e.g. "scanner.range_max"
  std::variant<double*, int*, bool*, NoReturn*> ptr;
  double scale = 1.0;  // file value × scale = struct value (degrees -> radians)
};

void add_pose(std::vector<Field>& f, const std::string& prefix, Pose6& p) {
  f.push_back({prefix + ".x", &p.x});
  f.push_back({prefix + ".y", &p.y});
  f.push_back({prefix + ".z", &p.z});
  f.push_back({prefix + ".roll_deg", &p.roll, kDeg});
  f.push_back({prefix + ".pitch_deg", &p.pitch, kDeg});
  f.push_back({prefix + ".yaw_deg", &p.yaw, kDeg});
}

std::vector<Field> fields(SimulationParams& p) {
  std::vector<Field> f;
  f.push_back({"threads", &p.threads});
  ArenaParams& a = p.arena;
  for (auto [k, v] : std::initializer_list<std::pair<const char*, double*>>{
           {"path_width", &a.path_width}, {"block_length", &a.block_length}, {"block_width", &a.block_width},
           {"stepfield_length", &a.stepfield_length}, {"wall_height", &a.wall_height},
           {"wall_thickness", &a.wall_thickness}, {"ramp_deg", &a.ramp_deg}, {"ramp_length", &a.ramp_length},
           {"steep_ramp_deg", &a.steep_ramp_deg}, {"stepfield_cell", &a.stepfield_cell},
           {"stepfield_max_height", &a.stepfield_max_height}, {"fiducial_size", &a.fiducial_size}})
    f.push_back({std::string("arena.") + k, v});
  for (auto [k, v] : std::initializer_list<std::pair<const char*, bool*>>{{"sideways_ramps", &a.sideways_ramps},
                                                                          {"ridge_ramps", &a.ridge_ramps},
                                                                          {"steep_ramps", &a.steep_ramps},
                                                                          {"stairs", &a.stairs},
                                                                          {"second_level", &a.second_level}})
    f.push_back({std::string("arena.") + k, v});
  f.push_back({"arena.clutter_boxes", &a.clutter_boxes});
  f.push_back({"arena.fiducials", &a.fiducials});
  LaserScannerParams& s = p.sensor.scanner;
  for (auto [k, v] : std::initializer_list<std::pair<const char*, double*>>{
           {"fov_deg", &s.fov_deg}, {"step_deg", &s.step_deg}, {"range_min", &s.range_min},
           {"range_max", &s.range_max}, {"scan_rate_hz", &s.scan_rate_hz}, {"mirror_fraction", &s.mirror_fraction},
           {"noise_sigma_near", &s.noise_sigma_near}, {"noise_near_limit", &s.noise_near_limit},
           {"noise_relative_far", &s.noise_relative_far}, {"range_resolution", &s.range_resolution},
           {"dropout_probability", &s.dropout_probability}})
    f.push_back({std::string("scanner.") + k, v});
  f.push_back({"scanner.no_return", &s.no_return});
  f.push_back({"scanner.noise", &s.noise});
  TiltActuatorParams& t = p.sensor.tilt;
  for (auto [k, v] : std::initializer_list<std::pair<const char*, double*>>{
           {"start_deg", &t.start_deg}, {"end_deg", &t.end_deg}, {"sweep_time_s", &t.sweep_time_s},
           {"sample_rate_hz", &t.sample_rate_hz}, {"angle_noise_deg", &t.angle_noise_deg},
           {"latency_s", &t.latency_s}, {"resolution_deg", &t.resolution_deg}})
    f.push_back({std::string("tilt.") + k, v});
  f.push_back({"tilt.noise", &t.noise});
  add_pose(f, "mount.tilt_in_robot", p.sensor.mount.tilt_in_robot);
  add_pose(f, "mount.scanner_in_tilt", p.sensor.mount.scanner_in_tilt);
  PathParams& pa = p.path;
  for (auto [k, v] : std::initializer_list<std::pair<const char*, double*>>{
           {"stop_spacing_m", &pa.stop_spacing_m}, {"loops", &pa.loops}, {"lateral_jitter_m", &pa.lateral_jitter_m},
           {"yaw_jitter_deg", &pa.yaw_jitter_deg}, {"speed_mps", &pa.speed_mps}, {"settle_s", &pa.settle_s},
           {"footprint_half_length", &pa.footprint_half_length},
           {"footprint_half_width", &pa.footprint_half_width}})
    f.push_back({std::string("path.") + k, v});
  f.push_back({"path.laps", &pa.laps});
  OdometryNoiseParams& o = p.odometry;
  f.push_back({"odometry.enabled", &o.enabled});
  for (auto [k, v] : std::initializer_list<std::pair<const char*, double*>>{
           {"trans_bias", &o.trans_bias}, {"trans_noise", &o.trans_noise}, {"lateral_noise", &o.lateral_noise},
           {"rot_noise", &o.rot_noise}, {"rot_noise_per_m_deg", &o.rot_noise_per_m_deg},
           {"heading_drift_deg_per_m", &o.heading_drift_deg_per_m}, {"slip_probability", &o.slip_probability},
           {"slip_probability_rough", &o.slip_probability_rough}, {"slip_trans_m", &o.slip_trans_m},
           {"slip_yaw_deg", &o.slip_yaw_deg}, {"imu_sigma_deg", &o.imu_sigma_deg}})
    f.push_back({std::string("odometry.") + k, v});
  return f;
}

[[noreturn]] void fail(const std::string& name, const YAML::Mark& mark, const std::string& what) {
  throw ParseError(name, ParseError::Where::kLine, static_cast<std::size_t>(mark.line + 1), what);
}

void apply(const YAML::Node& node, const std::string& prefix, std::vector<Field>& table, const std::string& name) {
  if (!node.IsMap()) fail(name, node.Mark(), (prefix.empty() ? std::string("the profile") : "'" + prefix + "'") +
                                                 " must be a mapping of keys to values");
  for (const auto& kv : node) {
    const std::string key = kv.first.as<std::string>();
    const std::string path = prefix.empty() ? key : prefix + "." + key;
    const YAML::Node& value = kv.second;
    if (value.IsMap()) {
      apply(value, path, table, name);
      continue;
    }
    Field* field = nullptr;
    for (Field& f : table)
      if (f.path == path) field = &f;
    if (field == nullptr) fail(name, kv.first.Mark(), "unknown key '" + path + "'");
    if (!value.IsScalar()) fail(name, value.Mark(), "'" + path + "' needs a single value");
    try {
      std::visit(
          [&](auto* ptr) {
            using T = std::remove_pointer_t<decltype(ptr)>;
            if constexpr (std::is_same_v<T, double>) {
              *ptr = value.as<double>() * field->scale;
            } else if constexpr (std::is_same_v<T, int>) {
              *ptr = value.as<int>();
            } else if constexpr (std::is_same_v<T, bool>) {
              *ptr = value.as<bool>();
            } else {
              const std::string v = value.as<std::string>();
              if (v == "zero")
                *ptr = NoReturn::kZero;
              else if (v == "above_max")
                *ptr = NoReturn::kAboveMax;
              else
                fail(name, value.Mark(), "'" + path + "' must be zero or above_max, not '" + v + "'");
            }
          },
          field->ptr);
    } catch (const YAML::BadConversion&) {
      fail(name, value.Mark(), "'" + path + "' has a value of the wrong type: '" + value.Scalar() + "'");
    }
  }
}

}  // namespace

void parse_simulation_profile(const std::string& text, const std::string& name, SimulationParams& params) {
  YAML::Node root;
  try {
    root = YAML::Load(text);
  } catch (const YAML::ParserException& e) {
    fail(name, e.mark, e.msg);
  }
  if (root.IsNull()) return;  // empty profile: all defaults
  std::vector<Field> table = fields(params);
  apply(root, "", table, name);
  params.validate();
}

void load_simulation_profile(const std::filesystem::path& path, SimulationParams& params) {
  parse_simulation_profile(read_input_file(path), path.string(), params);
}

std::string simulation_profile_yaml(const SimulationParams& params_in) {
  SimulationParams params = params_in;
  std::vector<Field> table = fields(params);
  std::string out =
      "# rescuemap simulator profile (rescuemap simulate --profile FILE). Every key is optional;\n"
      "# omitted keys keep the built-in defaults. Metres, seconds, degrees where the key says _deg.\n";
  std::vector<std::string> open;  // current section path
  for (const Field& f : table) {
    std::vector<std::string> parts;
    std::stringstream ss(f.path);
    for (std::string p; std::getline(ss, p, '.');) parts.push_back(p);
    const std::string key = parts.back();
    parts.pop_back();
    std::size_t common = 0;
    while (common < open.size() && common < parts.size() && open[common] == parts[common]) ++common;
    open.resize(common);
    for (std::size_t i = common; i < parts.size(); ++i) {
      out += std::string(2 * i, ' ') + parts[i] + ":\n";
      open.push_back(parts[i]);
    }
    const std::string indent(2 * parts.size(), ' ');
    const std::string value = std::visit(
        [&](auto* ptr) -> std::string {
          using T = std::remove_pointer_t<decltype(ptr)>;
          if constexpr (std::is_same_v<T, double>)
            return fmt::format("{}", *ptr / f.scale);
          else if constexpr (std::is_same_v<T, int>)
            return fmt::format("{}", *ptr);
          else if constexpr (std::is_same_v<T, bool>)
            return *ptr ? "true" : "false";
          else
            return *ptr == NoReturn::kZero ? "zero" : "above_max";
        },
        f.ptr);
    out += indent + key + ": " + value + "\n";
  }
  return out;
}

}  // namespace rescuemap::app
