#include "rescuemap/server/profile.hpp"

#include <cmath>
#include <fstream>
#include <sstream>

#include <fmt/core.h>

#include "rescuemap/config/yaml.hpp"
#include "rescuemap/core/error.hpp"
#include "rescuemap/mapping/mapper_schema.hpp"

namespace rescuemap::server {

namespace fs = std::filesystem;

SourceKind source_kind_from_name(const std::string& n) {
  for (SourceKind k : {SourceKind::kSimulation, SourceKind::kSimulationRaw, SourceKind::kRawLog, SourceKind::kDump,
                       SourceKind::kDirectory})
    if (n == source_kind_name(k)) return k;
  throw InvalidArgument(fmt::format("must be one of simulation, simulation_raw, raw_log, dump, directory, not '{}'", n));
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

namespace {

using config::Range;
using P = ServeProfile;

// The sections of a serve profile around mapper:, in file order.
void add_profile_and_source(config::Schema<ServeProfile>& x) {
  x.text("profile", &P::name, "the profile's name (printed when serve starts)")
      .section("source", "where the scans come from")
      .enumeration_fn("source.type", &P::source,
                      {SourceKind::kSimulation, SourceKind::kSimulationRaw, SourceKind::kRawLog, SourceKind::kDump,
                       SourceKind::kDirectory},
                      source_kind_name, source_kind_from_name,
                      "the simulated robot (clouds, or raw 2D scans through 3D assembly), a raw log, a dump, a "
                      "directory of scans; a simulation kind becomes the input's kind when an input is given")
      .text("source.input", &P::input, "path of a raw log, dump, scan directory or ROS bag (\"\" = none)")
      .text("source.pace", &P::pace,
            "real (9 s per scan, the thesis robot), max, or a speed-up factor N in (0, 1e6] (9/N s per scan)",
            [](const std::string& v) {
              try {
                (void)pace_period_s(v);
              } catch (const InvalidArgument&) {
                throw InvalidArgument("needs real, max or a speed-up factor in (0, 1e6], not '" + v + "'");
              }
            })
      .count("source.seed", &P::seed, "", {}, "simulation seed: same seed, same run")
      .count("source.max_scans", &P::max_scans, "", Range::closed(0, 1e9), "map at most this many scans; 0 = all");
}

void add_sinks_and_server(config::Schema<ServeProfile>& x) {
  x.section("sinks", "where the results go")
      .boolean("sinks.publish", &P::publish, "live map publisher (HTTP + Server-Sent Events)")
      .text("sinks.dump", &P::dump, "dump sink directory: every 3D scan and pose change (\"\" = off)")
      .boolean("sinks.resume", &P::resume, "resume from a dump found in sinks.dump")
      .text("sinks.map", &P::map_out, "directory for map.ply + trajectory.tum at the end (\"\" = off)")
      .section("server", "the HTTP server")
      .text("server.listen", &P::listen, "address to listen on; anything but loopback needs a token")
      .integer("server.port", &P::port, "", Range::closed(0, 65535), "TCP port; 0 = any free port")
      .boolean("server.open_viewer", &P::open_viewer, "open the viewer in a local browser (xdg-open, chromium)")
      .boolean("server.exit_when_done", &P::exit_when_done,
               "stop serving when mapping is done (false: serve the finished map until Ctrl-C)");
  x.nest("terrain.", &P::terrain, live_terrain_schema(),
         "the live traversability layer (GET /api/terrain, docs/terrain.md): the terrain command's keys "
         "(docs/config.md, \"Terrain\") that a live layer uses");
  x.boolean("terrain.enabled", &P::terrain_layer, "compute the layer when asked (with sinks.publish)");
}

// The old flat mapper keys, spelled from the profile's root.
config::ReadOptions profile_read_options() {
  config::ReadOptions opt;
  for (const auto& [old_key, new_key] : legacy_mapper_aliases())
    opt.aliases.emplace_back("mapper." + old_key, "mapper." + new_key);
  opt.ignore = {"description"};
  return opt;
}

}  // namespace

const config::Schema<ServeProfile>& serve_profile_schema() {
  static const config::Schema<ServeProfile> s = [] {
    config::Schema<ServeProfile> x;
    add_profile_and_source(x);
    x.nest("mapper.", &P::mapper, mapper_schema(), "the keys of a map profile (profiles/map-default.yaml, docs/config.md)");
    add_sinks_and_server(x);
    return x;
  }();
  return s;
}

const config::Schema<ServeProfile>& serve_settings_schema() {
  static const config::Schema<ServeProfile> s = [] {
    config::Schema<ServeProfile> x;
    add_profile_and_source(x);
    add_sinks_and_server(x);
    return x;
  }();
  return s;
}

std::string serve_profile_yaml(const ServeProfile& p) {
  return config::to_yaml(serve_profile_schema(), p,
                         "# rescuemap serve profile (rescuemap serve --profile FILE). Every key is optional; omitted\n"
                         "# keys keep the defaults (server/src/profile.cpp's schema; docs/server.md is the table).\n"
                         "# Flags override a profile; `rescuemap serve --print-profile [--profile P] [flags]` prints\n"
                         "# the effective profile in this form.\n\n");
}

std::string serve_profile_table() { return config::markdown_table(serve_settings_schema(), ServeProfile{}); }

void ServeProfile::validate() const {
  config::check(serve_profile_schema(), *this);  // port, max_scans, the mapper's and the terrain layer's ranges
  (void)pace_period_s(pace);
  if ((source == SourceKind::kRawLog || source == SourceKind::kDump || source == SourceKind::kDirectory) &&
      input.empty())
    throw InvalidArgument(fmt::format("source = {} needs an input path (--input)", source_kind_name(source)));
  mapper.validate();   // the mapper's cross-field rules
  terrain.validate();  // the robot's belly under its top, the cost weights
}

ServeProfile parse_profile(const std::string& yaml, const std::string& file) {
  ServeProfile p;
  const config::ReadResult r = config::read_yaml(serve_profile_schema(), config::parse_yaml_text(yaml, file), p, file,
                                                 profile_read_options());
  p.warnings = r.warnings;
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
