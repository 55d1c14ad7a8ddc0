#include "map_config.hpp"

#include <set>
#include <sstream>
#include <utility>

#include "rescuemap/core/error.hpp"
#include "rescuemap/io/input_file.hpp"

namespace rescuemap::app {

void MapInputParams::validate() const {
  require_in_range("input.min_range", min_range, 0.0, 1e4);
  require_in_range("input.max_range", max_range, 0.0, 1e4);
  if (max_range > 0.0 && max_range <= min_range)
    throw InvalidArgument("input.max_range must be larger than input.min_range (or 0 = off)");
}

void MapConfig::validate() const {
  mapper.validate();
  input.validate();
}

namespace {

[[noreturn]] void fail(const std::string& source, const YAML::Node& node, const std::string& what) {
  const YAML::Mark m = node.Mark();
  if (m.line >= 0) throw ParseError(source, ParseError::Where::kLine, static_cast<std::size_t>(m.line) + 1, what);
  throw ParseError(source, ParseError::Where::kNone, 0, what);
}

// Reads the keys of one mapping, refusing unknown ones.
class Section {
 public:
  Section(const YAML::Node& node, std::string prefix, const std::string& source)
      : node_(node), prefix_(std::move(prefix)), source_(source) {
    if (node_ && !node_.IsNull() && !node_.IsMap()) fail(source_, node_, "'" + prefix_ + "' must be a mapping");
  }
  ~Section() = default;

  template <typename T>
  void get(const char* key, T& value) {
    known_.insert(key);
    if (!node_ || node_.IsNull()) return;
    const YAML::Node v = node_[key];
    if (!v) return;
    try {
      value = v.as<T>();
    } catch (const YAML::Exception&) {
      fail(source_, v, "'" + name(key) + "' has the wrong type");
    }
  }
  void get_name(const char* key, std::string& value) { get(key, value); }
  YAML::Node child(const char* key) {
    known_.insert(key);
    if (!node_ || node_.IsNull()) return YAML::Node();
    return node_[key];
  }
  // Call after all get(): unknown keys are errors (a typo would silently keep a default).
  void check_unknown() const {
    if (!node_ || !node_.IsMap()) return;
    for (const auto& kv : node_) {
      const std::string k = kv.first.as<std::string>();
      if (!known_.count(k)) {
        std::string list;
        for (const auto& s : known_) list += (list.empty() ? "" : ", ") + s;
        fail(source_, kv.first, "unknown key '" + name(k.c_str()) + "' (known here: " + list + ")");
      }
    }
  }
  std::string name(const char* key) const { return prefix_.empty() ? key : prefix_ + "." + key; }
  const YAML::Node& node() const { return node_; }

 private:
  const YAML::Node node_;  // const: operator[] must never insert keys while reading
  std::string prefix_;
  const std::string& source_;
  std::set<std::string> known_;
};

template <typename Enum>
void get_enum(Section& s, const char* key, Enum& value, Enum (*from_name)(const std::string&),
              const std::string& source) {
  std::string n;
  s.get_name(key, n);
  if (n.empty()) return;
  try {
    value = from_name(n);
  } catch (const InvalidArgument& e) {
    fail(source, s.node()[key], e.what());
  }
}

}  // namespace

// The relax: and loop: sections, spelled once for reading and writing: fn(key, member).
template <class P, class F>
void relax_fields(P& r, F&& fn) {
  fn("enabled", r.enabled);
  fn("link_dist", r.link_dist);
  fn("link_min_gap", r.link_min_gap);
  fn("link_max_per_scan", r.link_max_per_scan);
  fn("link_min_overlap", r.link_min_overlap);
  fn("link_iterations", r.link_iterations);
  fn("rounds", r.rounds);
  fn("round_tolerance_m", r.round_tolerance_m);
  fn("round_tolerance_deg", r.round_tolerance_deg);
  fn("max_iterations", r.max_iterations);
  fn("outlier_m", r.outlier_m);
  fn("outlier_deg", r.outlier_deg);
}

template <class P, class F>
void loop_fields(P& l, F&& fn) {
  fn("enabled", l.enabled);
  fn("min_gap", l.min_gap);
  fn("excursion", l.excursion);
  fn("min_excursion_gap", l.min_excursion_gap);
  fn("min_radius", l.min_radius);
  fn("max_radius", l.max_radius);
  fn("sigma_factor", l.sigma_factor);
  fn("max_candidates", l.max_candidates);
  fn("descriptor", l.descriptor);
  fn("descriptor_max_distance", l.descriptor_max_distance);
  fn("submap_half_width", l.submap_half_width);
  fn("verify_max_dist", l.verify_max_dist);
  fn("verify_min_dist", l.verify_min_dist);
  fn("verify_iterations", l.verify_iterations);
  fn("min_overlap", l.min_overlap);
  fn("agree_m", l.agree_m);
  fn("agree_deg", l.agree_deg);
  fn("consistency_m", l.consistency_m);
  fn("consistency_deg", l.consistency_deg);
  fn("confirm_window", l.confirm_window);
  fn("drift_translation", l.drift.drift_translation);
  fn("floor_translation", l.drift.floor_translation);
  fn("drift_rotation_deg", l.drift.drift_rotation_deg);
  fn("floor_rotation_deg", l.drift.floor_rotation_deg);
  fn("scan_context_rings", l.scan_context.num_rings);
  fn("scan_context_sectors", l.scan_context.num_sectors);
  fn("scan_context_max_radius", l.scan_context.max_radius);
  fn("scan_context_height_offset", l.scan_context.height_offset);
}

void apply_map_yaml(const YAML::Node& root, MapConfig& c, const std::string& source) {
  if (!root || root.IsNull()) return;
  Section top(root, "", source);
  MapperParams& m = c.mapper;
  get_enum(top, "strategy", m.strategy, strategy_from_name, source);
  top.get("threads", m.threads);
  top.get("min_points", m.min_points);
  top.get("search_backend", m.search_backend);
  top.get("metascan_backend", m.metascan_backend);
  {
    Section s(top.child("icp"), "icp", source);
    get_enum(s, "minimizer", m.icp.minimizer, minimizer_from_name, source);
    s.get("max_dist", m.icp.max_dist);
    s.get("shrink", m.icp.shrink);
    s.get("min_dist", m.icp.min_dist);
    s.get("max_iterations", m.icp.max_iterations);
    s.get("epsilon", m.icp.epsilon);
    s.get("relative_mse", m.icp.relative_mse);
    s.get("rotation_eps", m.icp.rotation_eps);
    s.get("translation_eps", m.icp.translation_eps);
    get_enum(s, "kernel", m.icp.kernel, robust_kernel_from_name, source);
    s.get("kernel_scale", m.icp.kernel_scale);
    s.check_unknown();
  }
  {
    Section s(top.child("voxel"), "voxel", source);
    s.get("size", m.voxel.size);
    get_enum(s, "mode", m.voxel.mode, voxel_mode_from_name, source);
    s.check_unknown();
  }
  {
    Section s(top.child("sparse_map"), "sparse_map", source);
    s.get("enabled", m.sparse_map.enabled);
    s.get("min_dist", m.sparse_map.min_dist);
    s.check_unknown();
  }
  {
    Section s(top.child("rejection"), "rejection", source);
    s.get("max_jump_translation", m.rejection.max_jump_translation);
    s.get("max_jump_rotation_deg", m.rejection.max_jump_rotation_deg);
    s.get("min_inlier_ratio", m.rejection.min_inlier_ratio);
    s.check_unknown();
  }
  {
    Section s(top.child("iterate"), "iterate", source);
    s.get("max_passes", m.iterate.max_passes);
    s.get("tolerance_m", m.iterate.tolerance_m);
    s.get("tolerance_deg", m.iterate.tolerance_deg);
    s.check_unknown();
  }
  {
    Section s(top.child("relax"), "relax", source);
    relax_fields(m.relax, [&](const char* key, auto& v) { s.get(key, v); });
    s.check_unknown();
  }
  {
    Section s(top.child("loop"), "loop", source);
    loop_fields(m.loop, [&](const char* key, auto& v) { s.get(key, v); });
    s.check_unknown();
  }
  {
    Section s(top.child("input"), "input", source);
    s.get("min_range", c.input.min_range);
    s.get("max_range", c.input.max_range);
    s.check_unknown();
  }
  top.check_unknown();
}

void load_map_profile(const std::filesystem::path& file, MapConfig& config) {
  YAML::Node root;
  require_regular_file(file);  // YAML::LoadFile would block on a FIFO
  try {
    root = YAML::LoadFile(file.string());
  } catch (const YAML::BadFile&) {
    throw ParseError(file.string(), ParseError::Where::kNone, 0, "cannot read the profile");
  } catch (const YAML::ParserException& e) {
    throw ParseError(file.string(), ParseError::Where::kLine, static_cast<std::size_t>(e.mark.line) + 1, e.msg);
  }
  apply_map_yaml(root, config, file.string());
}

void apply_map_yaml_text(const std::string& text, MapConfig& config, const std::string& source) {
  YAML::Node root;
  try {
    root = YAML::Load(text);
  } catch (const YAML::ParserException& e) {
    throw ParseError(source, ParseError::Where::kLine, static_cast<std::size_t>(e.mark.line) + 1, e.msg);
  }
  apply_map_yaml(root, config, source);
}

void apply_dump_config_text(const std::string& text, MapConfig& config, const std::string& source) {
  YAML::Node root;
  try {
    root = YAML::Load(text);
  } catch (const YAML::ParserException& e) {
    throw ParseError(source, ParseError::Where::kLine, static_cast<std::size_t>(e.mark.line) + 1, e.msg);
  }
  if (!root.IsMap()) return apply_map_yaml(root, config, source);
  if (root["profile"] || root["sinks"] || root["server"] || root["source"]) {
    // A dump from an older `serve`, which recorded its whole serve profile: only its mapper
    // section (server/src/profile.cpp: strategy threads max_dist max_iterations min_points
    // voxel) says how the scans were mapped; the rest (source, sinks, server) does not apply.
    MapperParams& m = config.mapper;
    if (const YAML::Node s = root["mapper"]) {
      try {
        if (s["strategy"]) m.strategy = strategy_from_name(s["strategy"].as<std::string>());
        if (s["threads"]) m.threads = m.icp.threads = s["threads"].as<int>();
        if (s["max_dist"]) m.icp.max_dist = s["max_dist"].as<double>();
        if (s["max_iterations"]) m.icp.max_iterations = s["max_iterations"].as<int>();
        if (s["min_points"]) m.min_points = s["min_points"].as<int>();
        if (s["voxel"]) m.voxel.size = s["voxel"].as<double>();
      } catch (const YAML::Exception& e) {
        throw ParseError(source, ParseError::Where::kLine, static_cast<std::size_t>(e.mark.line) + 1, e.msg);
      }
    }
    return;
  }
  // `serve` records the map profile plus a "recording" section (source, seed, ...): the
  // settings of the run that are not the mapper's; map plays the recorded scans instead.
  root.remove("recording");
  apply_map_yaml(root, config, source);
}

std::string map_config_yaml(const MapConfig& c) {
  const MapperParams& m = c.mapper;
  YAML::Emitter e;
  e.SetDoublePrecision(17);  // round-trips every double exactly (a dump replays bit-identically)
  e << YAML::BeginMap;
  e << YAML::Key << "strategy" << YAML::Value << strategy_name(m.strategy);
  e << YAML::Key << "threads" << YAML::Value << m.threads;
  e << YAML::Key << "min_points" << YAML::Value << m.min_points;
  e << YAML::Key << "search_backend" << YAML::Value << m.search_backend;
  e << YAML::Key << "metascan_backend" << YAML::Value << m.metascan_backend;
  e << YAML::Key << "icp" << YAML::Value << YAML::BeginMap;
  e << YAML::Key << "minimizer" << YAML::Value << minimizer_name(m.icp.minimizer);
  e << YAML::Key << "max_dist" << YAML::Value << m.icp.max_dist;
  e << YAML::Key << "shrink" << YAML::Value << m.icp.shrink;
  e << YAML::Key << "min_dist" << YAML::Value << m.icp.min_dist;
  e << YAML::Key << "max_iterations" << YAML::Value << m.icp.max_iterations;
  e << YAML::Key << "epsilon" << YAML::Value << m.icp.epsilon;
  e << YAML::Key << "relative_mse" << YAML::Value << m.icp.relative_mse;
  e << YAML::Key << "rotation_eps" << YAML::Value << m.icp.rotation_eps;
  e << YAML::Key << "translation_eps" << YAML::Value << m.icp.translation_eps;
  e << YAML::Key << "kernel" << YAML::Value << robust_kernel_name(m.icp.kernel);
  e << YAML::Key << "kernel_scale" << YAML::Value << m.icp.kernel_scale;
  e << YAML::EndMap;
  e << YAML::Key << "voxel" << YAML::Value << YAML::BeginMap;
  e << YAML::Key << "size" << YAML::Value << m.voxel.size;
  e << YAML::Key << "mode" << YAML::Value << voxel_mode_name(m.voxel.mode);
  e << YAML::EndMap;
  e << YAML::Key << "sparse_map" << YAML::Value << YAML::BeginMap;
  e << YAML::Key << "enabled" << YAML::Value << m.sparse_map.enabled;
  e << YAML::Key << "min_dist" << YAML::Value << m.sparse_map.min_dist;
  e << YAML::EndMap;
  e << YAML::Key << "rejection" << YAML::Value << YAML::BeginMap;
  e << YAML::Key << "max_jump_translation" << YAML::Value << m.rejection.max_jump_translation;
  e << YAML::Key << "max_jump_rotation_deg" << YAML::Value << m.rejection.max_jump_rotation_deg;
  e << YAML::Key << "min_inlier_ratio" << YAML::Value << m.rejection.min_inlier_ratio;
  e << YAML::EndMap;
  e << YAML::Key << "iterate" << YAML::Value << YAML::BeginMap;
  e << YAML::Key << "max_passes" << YAML::Value << m.iterate.max_passes;
  e << YAML::Key << "tolerance_m" << YAML::Value << m.iterate.tolerance_m;
  e << YAML::Key << "tolerance_deg" << YAML::Value << m.iterate.tolerance_deg;
  e << YAML::EndMap;
  auto emit = [&e](const char* key, const auto& v) { e << YAML::Key << key << YAML::Value << v; };
  e << YAML::Key << "relax" << YAML::Value << YAML::BeginMap;
  relax_fields(m.relax, emit);
  e << YAML::EndMap;
  e << YAML::Key << "loop" << YAML::Value << YAML::BeginMap;
  loop_fields(m.loop, emit);
  e << YAML::EndMap;
  e << YAML::Key << "input" << YAML::Value << YAML::BeginMap;
  e << YAML::Key << "min_range" << YAML::Value << c.input.min_range;
  e << YAML::Key << "max_range" << YAML::Value << c.input.max_range;
  e << YAML::EndMap;
  e << YAML::EndMap;
  return std::string("# rescuemap map: effective configuration (see profiles/map-default.yaml)\n") + e.c_str() + "\n";
}

}  // namespace rescuemap::app
