#include "rescuemap/server/profile.hpp"

#include <cmath>
#include <fstream>
#include <set>
#include <sstream>

#include <fmt/core.h>
#include <yaml-cpp/yaml.h>

#include "rescuemap/config/yaml.hpp"
#include "rescuemap/core/error.hpp"
#include "rescuemap/mapping/mapper_schema.hpp"

namespace rescuemap::server {

namespace fs = std::filesystem;

SourceKind source_kind_from_name(const std::string& n) {
  if (n == "simulation") return SourceKind::kSimulation;
  if (n == "simulation_raw") return SourceKind::kSimulationRaw;
  if (n == "raw_log") return SourceKind::kRawLog;
  if (n == "dump") return SourceKind::kDump;
  if (n == "directory") return SourceKind::kDirectory;
  throw InvalidArgument(fmt::format("source = {} is not one of simulation, simulation_raw, raw_log, dump, directory", n));
}

const char* source_kind_name(SourceKind k) {
  switch (k) {
    case SourceKind::kSimulation: return "simulation";
    case SourceKind::kSimulationRaw: return "simulation_raw";
    case SourceKind::kRawLog: return "raw_log";
    case SourceKind::kDump: return "dump";
    case SourceKind::kDirectory: return "directory";
  }
  return "?";
}

double pace_period_s(const std::string& pace) {
  if (pace == "real") return kRealScanPeriodS;
  if (pace == "max") return 0.0;
  double factor = 0.0;
  std::size_t used = 0;
  try {
    factor = std::stod(pace, &used);
  } catch (const std::exception&) {
    used = 0;
  }
  if (used != pace.size() || !std::isfinite(factor) || factor <= 0.0 || factor > 1e6)
    throw InvalidArgument(fmt::format("pace = {} is not real, max, or a speed-up factor in (0, 1e6]", pace));
  return kRealScanPeriodS / factor;
}

void ServeProfile::validate() const {
  (void)pace_period_s(pace);
  require_in_range("port", port, 0, 65535);
  require_in_range("max_scans", static_cast<double>(max_scans), 0, 1e9);
  if ((source == SourceKind::kRawLog || source == SourceKind::kDump || source == SourceKind::kDirectory) &&
      input.empty())
    throw InvalidArgument(fmt::format("source = {} needs an input path (--input)", source_kind_name(source)));
  mapper.validate();
}

namespace {

[[noreturn]] void fail_at(const std::string& file, const YAML::Node& n, const std::string& what) {
  throw ParseError(file, ParseError::Where::kLine, static_cast<std::size_t>(n.Mark().line + 1), what);
}

void check_keys(const std::string& file, const YAML::Node& map, const std::set<std::string>& allowed,
                const std::string& section) {
  if (!map.IsMap()) fail_at(file, map, section + " must be a mapping");
  for (const auto& kv : map) {
    const std::string key = kv.first.as<std::string>();
    if (!allowed.count(key)) {
      std::string list;
      for (const auto& a : allowed) list += fmt::format("{}{}", list.empty() ? "" : ", ", a);
      fail_at(file, kv.first, fmt::format("unknown key '{}' in {} (allowed: {})", key, section, list));
    }
  }
}

template <class T>
T get(const std::string& file, const YAML::Node& n, const char* key) {
  try {
    return n.as<T>();
  } catch (const YAML::Exception&) {
    fail_at(file, n, fmt::format("'{}' has a value of the wrong type", key));
  }
}

}  // namespace

ServeProfile parse_profile(const std::string& yaml, const std::string& file) {
  YAML::Node root;
  try {
    root = YAML::Load(yaml);
  } catch (const YAML::ParserException& e) {
    throw ParseError(file, ParseError::Where::kLine, static_cast<std::size_t>(e.mark.line + 1), e.msg);
  }
  ServeProfile p;
  if (root.IsNull()) return p;
  check_keys(file, root, {"profile", "description", "source", "mapper", "sinks", "server"}, "the profile");
  if (root["profile"]) p.name = get<std::string>(file, root["profile"], "profile");
  if (const YAML::Node s = root["source"]) {
    check_keys(file, s, {"type", "input", "pace", "seed", "max_scans"}, "source");
    try {
      if (s["type"]) p.source = source_kind_from_name(get<std::string>(file, s["type"], "type"));
      if (s["pace"]) {
        p.pace = get<std::string>(file, s["pace"], "pace");
        (void)pace_period_s(p.pace);
      }
    } catch (const InvalidArgument& e) {
      fail_at(file, s, e.what());
    }
    if (s["input"]) p.input = get<std::string>(file, s["input"], "input");
    if (s["seed"]) p.seed = get<std::uint64_t>(file, s["seed"], "seed");
    if (s["max_scans"]) p.max_scans = get<std::size_t>(file, s["max_scans"], "max_scans");
  }
  if (const YAML::Node m = root["mapper"]) {
    // The whole map profile schema (docs/config.md): shrink, rejection, loop, ... as in a map
    // profile; the old flat keys (voxel, max_dist, max_iterations) with a deprecation warning.
    config::ReadOptions opt;
    opt.aliases = legacy_mapper_aliases();
    opt.display_prefix = "mapper.";
    const config::ReadResult r = config::read_yaml(mapper_schema(), m, p.mapper, file, opt);
    p.warnings.insert(p.warnings.end(), r.warnings.begin(), r.warnings.end());
  }
  if (const YAML::Node s = root["sinks"]) {
    check_keys(file, s, {"publish", "dump", "resume", "map"}, "sinks");
    if (s["publish"]) p.publish = get<bool>(file, s["publish"], "publish");
    if (s["dump"] && !s["dump"].IsNull()) p.dump = get<std::string>(file, s["dump"], "dump");
    if (s["resume"]) p.resume = get<bool>(file, s["resume"], "resume");
    if (s["map"] && !s["map"].IsNull()) p.map_out = get<std::string>(file, s["map"], "map");
  }
  if (const YAML::Node s = root["server"]) {
    check_keys(file, s, {"listen", "port", "open_viewer", "exit_when_done"}, "server");
    if (s["listen"]) p.listen = get<std::string>(file, s["listen"], "listen");
    if (s["port"]) p.port = get<int>(file, s["port"], "port");
    if (s["open_viewer"]) p.open_viewer = get<bool>(file, s["open_viewer"], "open_viewer");
    if (s["exit_when_done"]) p.exit_when_done = get<bool>(file, s["exit_when_done"], "exit_when_done");
  }
  try {
    // Inputs are checked once the command line had its say (serve --input).
    ServeProfile q = p;
    q.input = q.input.empty() ? "-" : q.input;
    q.validate();
  } catch (const InvalidArgument& e) {
    throw ParseError(file, ParseError::Where::kLine, 1, e.what());
  }
  return p;
}

ServeProfile load_profile(const fs::path& file) {
  std::ifstream in(file, std::ios::binary);
  if (!in) throw ParseError(file.string(), ParseError::Where::kNone, 0, "cannot open profile");
  std::stringstream ss;
  ss << in.rdbuf();
  return parse_profile(ss.str(), file.string());
}

fs::path find_profile(const std::string& name_or_file) {
  std::error_code ec;
  if (fs::is_regular_file(name_or_file, ec)) return name_or_file;
  const std::vector<fs::path> places = {fs::path("profiles"), fs::path(RESCUEMAP_PROFILE_DIR)};
  std::string looked;
  for (const fs::path& dir : places) {
    const fs::path f = dir / (name_or_file + ".yaml");
    if (fs::is_regular_file(f, ec)) return f;
    looked += fmt::format(" {}", f.string());
  }
  throw InvalidArgument(fmt::format("profile '{}' not found (looked at{})", name_or_file, looked));
}

}  // namespace rescuemap::server
