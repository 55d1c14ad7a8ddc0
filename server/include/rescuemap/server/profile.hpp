#pragma once
// Serve profiles: which pipeline stages run, as the thesis's framework listed
// its modules in configuration files (../shared/docs/SYSTEM.md §7). The shipped
// profiles are profiles/mapping3D*.yaml. Every key is spelled once, in
// serve_profile_schema() (rescuemap/config/schema.hpp): parsing, the range
// checks of validate(), `serve --print-profile`, serve's flags and the key table
// of docs/server.md (a test checks it) come from it.

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "rescuemap/config/schema.hpp"
#include "rescuemap/mapping/mapper_params.hpp"
#include "rescuemap/server/live_terrain.hpp"

namespace rescuemap::server {

enum class SourceKind {
  kSimulation,     // the simulated robot (sim/robot_run.hpp), clouds as simulated
  kSimulationRaw,  // the simulated robot's raw 2D scans, through 3D assembly
  kRawLog,         // a recorded raw 2D log file (io/raw_log.hpp), through 3D assembly
  kDump,           // a dump written by the dump sink
  kDirectory,      // a 3DTK-style directory of scans
};
// "simulation", "simulation_raw", "raw_log", "dump", "directory".
SourceKind source_kind_from_name(const std::string& name);
const char* source_kind_name(SourceKind kind);

struct ServeProfile {
  std::string name = "custom";
  // source:
  SourceKind source = SourceKind::kSimulation;
  std::string input;           // path for raw_log / dump / directory ("" = none)
  std::string pace = "real";   // "real" (9 s per scan, the thesis robot), "max", or a speed-up factor N > 0
  std::uint64_t seed = 1;      // simulation seed
  std::size_t max_scans = 0;   // 0 = the whole source
  // mapper: the same keys as a map profile (rescuemap/mapping/mapper_schema.hpp, docs/config.md)
  MapperParams mapper;
  // sinks:
  bool publish = true;         // live map publisher (HTTP server)
  std::string dump;            // dump sink directory ("" = off)
  bool resume = true;          // resume from a dump found in `dump`
  std::string map_out;         // final map writer directory ("" = off)
  // server:
  std::string listen = "127.0.0.1";
  int port = 8080;
  bool open_viewer = false;    // open the viewer in a local browser (xdg-open / chromium)
  bool exit_when_done = false; // stop serving when mapping is done (default: serve until Ctrl-C)
  // terrain: the live traversability layer (GET /api/terrain): on with the publisher; the
  // robot and the grid as the terrain command's keys (live_terrain.hpp); its scanner origin
  // is no key (serve derives it from the source, or --terrain-sensor-in-scan).
  bool terrain_layer = true;
  LiveTerrainParams terrain;
  // Not a setting: deprecation warnings of the parse ("file:line: 'mapper.voxel' is deprecated, ...").
  std::vector<std::string> warnings;

  void validate() const;  // InvalidArgument naming the field and range
};

// The schema of a serve profile: profile, source:, mapper: (the keys of a map
// profile, mapper_schema.hpp, docs/config.md), sinks:, server:, terrain:.
const config::Schema<ServeProfile>& serve_profile_schema();
// The same without mapper: (the table of docs/server.md; docs/config.md has the mapper's keys).
const config::Schema<ServeProfile>& serve_settings_schema();
// The profile as YAML with every key's comment; parse_profile reads it back to an equal profile.
std::string serve_profile_yaml(const ServeProfile& profile);
// The key table of docs/server.md (`rescuemap serve --profile-docs`).
std::string serve_profile_table();

// Seconds between scans for a pace string: real -> 9, max -> 0, N -> 9 / N.
double pace_period_s(const std::string& pace);
inline constexpr double kRealScanPeriodS = 9.0;  // one 3D scan per stop on the thesis robot

// Parses a profile (YAML) through the schema. Unknown keys and bad values throw
// ParseError with the file name and the 1-based line (out-of-range values with the range).
ServeProfile parse_profile(const std::string& yaml, const std::string& file_name);
ServeProfile load_profile(const std::filesystem::path& file);
// A profile file path, or a NAME looked up as NAME.yaml in ./profiles and in the
// source tree's profiles/ (compile-time path). Throws InvalidArgument listing the
// places looked at.
std::filesystem::path find_profile(const std::string& name_or_file);

}  // namespace rescuemap::server
