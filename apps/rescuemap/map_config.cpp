#include "map_config.hpp"

#include <cstdio>

#include "rescuemap/config/yaml.hpp"
#include "rescuemap/core/error.hpp"
#include "rescuemap/io/input_file.hpp"
#include "rescuemap/mapping/mapper_schema.hpp"
#include "rescuemap/sim/simulation_schema.hpp"
#include "rescuemap/terrain/terrain_schema.hpp"

namespace rescuemap::app {

namespace {

const config::Schema<MapInputParams>& input_schema() {
  static const config::Schema<MapInputParams> s = [] {
    config::Schema<MapInputParams> x;
    x.num("min_range", &MapInputParams::min_range, "m", config::Range::closed(0, 1e4),
          "drop points closer than this to the scanner; 0 = off")
        .num("max_range", &MapInputParams::max_range, "m", config::Range::closed(0, 1e4),
             "drop points farther than this; 0 = off (else larger than min_range)");
    return x;
  }();
  return s;
}

void print_config_warnings(const config::ReadResult& r) {
  for (const std::string& w : r.warnings) std::fprintf(stderr, "warning: %s\n", w.c_str());
}

const char* const kMapProfileHeader =
    "# rescuemap map profile. Every key is optional: a missing key keeps the default of its\n"
    "# parameter struct (the schemas in include/rescuemap/mapping/mapper_schema.hpp; docs/config.md\n"
    "# is the table). CLI flags override a profile; `rescuemap map --print-config [--profile FILE]\n"
    "# [flags]` prints the effective configuration in this form, and profiles/map-default.yaml is\n"
    "# that output for the defaults (a test checks it). Out-of-range values are refused with the\n"
    "# allowed range. Units: metres, degrees where a key says _deg.\n\n";

}  // namespace

void MapInputParams::validate() const {
  config::check(input_schema(), *this, "input.");
  if (max_range > 0.0 && max_range <= min_range)
    throw InvalidArgument("input.max_range must be larger than input.min_range (or 0 = off)");
}

void MapConfig::validate() const {
  mapper.validate();
  input.validate();
}

const config::Schema<MapConfig>& map_config_schema() {
  static const config::Schema<MapConfig> s = [] {
    config::Schema<MapConfig> x;
    x.nest("", &MapConfig::mapper, mapper_schema())
        .nest("input.", &MapConfig::input, input_schema(),
              "applied when reading a scan directory (not to a dump, which holds what was mapped)");
    return x;
  }();
  return s;
}

void apply_map_yaml(const YAML::Node& root, MapConfig& c, const std::string& source) {
  print_config_warnings(config::read_yaml(map_config_schema(), root, c, source));
}

void load_map_profile(const std::filesystem::path& file, MapConfig& config) {
  // read_input_file: a clear error for a missing file, a directory or a FIFO.
  apply_map_yaml_text(read_input_file(file), config, file.string());
}

void apply_map_yaml_text(const std::string& text, MapConfig& config, const std::string& source) {
  apply_map_yaml(config::parse_yaml_text(text, source), config, source);
}

void apply_dump_config_text(const std::string& text, MapConfig& config, const std::string& source) {
  const YAML::Node root = config::parse_yaml_text(text, source);
  if (root.IsMap() && (root["profile"] || root["sinks"] || root["server"] || root["source"])) {
    // A dump from an older `serve`, which recorded its whole serve profile: only its mapper
    // section says how the scans were mapped; the rest (source, sinks, server) does not apply.
    // Read as serve reads it: the full schema, old flat keys with a warning.
    if (const YAML::Node m = root["mapper"]) {
      config::ReadOptions opt;
      opt.aliases = legacy_mapper_aliases();
      print_config_warnings(config::read_yaml(mapper_schema(), m, config.mapper, source, opt));
    }
    return;
  }
  // `serve` records the map profile plus a "recording" section (source, seed, ...): the
  // settings of the run that are not the mapper's; map plays the recorded scans instead.
  config::ReadOptions opt;
  opt.ignore = {"recording"};
  print_config_warnings(config::read_yaml(map_config_schema(), root, config, source, opt));
}

std::string map_config_yaml(const MapConfig& c) { return config::to_yaml(map_config_schema(), c, kMapProfileHeader); }

std::string config_docs_markdown() {
  std::string md =
      "# Configuration reference\n\n"
      "Generated from the schemas (`rescuemap::config`, include/rescuemap/config/schema.hpp) by\n"
      "`rescuemap map --config-docs`; a test (ConfigDocs.CommittedFileIsGenerated) checks that this file\n"
      "equals the generated text, so edit the schemas, not this file, and regenerate:\n\n"
      "    build/release/apps/rescuemap/rescuemap map --config-docs > docs/config.md\n\n"
      "## One schema per parameter struct\n\n"
      "Each parameter struct has one schema (`Schema<T>`: dotted key, member, unit, allowed range,\n"
      "help, file-to-struct scale). Everything that spells a parameter is derived from it: reading a\n"
      "profile (unknown keys, wrong types and out-of-range values are refused naming the file, the\n"
      "line and the allowed range), writing one (`--print-config`, the config record of a dump),\n"
      "the range checks, the command-line flags of `map`, `demo`, `serve`, `simulate` and `terrain` (their help\n"
      "shows unit, range and the default from the struct) and this table. The structs' `validate()`\n"
      "check the ranges through the schema (`config::check`); only cross-field rules (`icp.min_dist <=\n"
      "icp.max_dist`, `loop.max_radius >= loop.min_radius`, ...) are written out there.\n"
      "A new parameter is one line in its struct's schema.\n\n"
      "The serve profile's own sections (`source:`, `sinks:`, `server:`) have their schema in the server\n"
      "library; their table is in docs/server.md (`rescuemap serve --profile-docs`, checked by a test).\n"
      "The sensor layer's structs (`scanner.`, `tilt.`, `mount.` below) have their schemas in\n"
      "rescuemap/sensor/sensor_schema.hpp, which the simulator's schema nests.\n\n"
      "## Precedence\n\n"
      "`rescuemap map`: parameter defaults < the dump's recorded profile (playback of a dump) <\n"
      "`--profile FILE` < flags (`--max-dist`, ... and `--set KEY=VALUE` for any key below).\n"
      "`rescuemap demo`: the shipped profiles/demo.yaml (compiled in) < `--map-profile FILE` < flags.\n"
      "`rescuemap serve`: defaults < the serve profile (its `mapper:` section has the same keys as a map\n"
      "profile; the old flat keys `max_dist`, `max_iterations` and `voxel` are still read with a\n"
      "deprecation warning) < flags (`--pace`, `--port`, ... and `--set KEY=VALUE` for any profile key,\n"
      "e.g. `--set mapper.icp.shrink=0.9`); `serve --print-profile` prints the result.\n"
      "`rescuemap simulate`: defaults < `--profile FILE` < `--threads` and `--set KEY=VALUE`.\n\n"
      "## Map profile (`rescuemap map --profile`, serve's `mapper:` section)\n\n"
      "profiles/map-default.yaml is `rescuemap map --print-config` for the defaults (a test checks it).\n"
      "The `input:` section belongs to `map` only.\n\n";
  md += config::markdown_table(map_config_schema(), MapConfig{});
  md +=
      "\n## Simulator profile (`rescuemap simulate --profile`, `rescuemap demo --profile`)\n\n"
      "profiles/sim-default.yaml is `rescuemap simulate --print-profile` for the defaults.\n\n";
  md += config::markdown_table(simulation_schema(), SimulationParams{});
  md +=
      "\n## Terrain (`rescuemap terrain`; a robot profile is its `robot:` section)\n\n"
      "`rescuemap terrain`: defaults < `--profile FILE` (these keys; `--print-config` writes the effective ones)\n"
      "< `--robot FILE` (profiles/robot-*.yaml: the `robot.` keys, under `robot:` or at the top level) < flags\n"
      "(`--cell`, `--stand-radius`, ...) < `--set KEY=VALUE` for any key below.\n"
      "Two surfaces in a cell are separated by `robot.height` (`elevation_params_for`), so the elevation\n"
      "grid's `overhang_gap` is no key here. Serve's live terrain layer takes `--robot` and its\n"
      "`--terrain-*` flags (docs/server.md).\n\n";
  md += config::markdown_table(terrain_schema(), TerrainParams{});
  return md;
}

}  // namespace rescuemap::app
