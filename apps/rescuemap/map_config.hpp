#pragma once
// The `map` subcommand's configuration: one YAML profile mapped onto the
// parameter structs (defaults live only in the structs), then CLI flags on top.
// Every key is spelled once, in the structs' schemas (map_config_schema():
// rescuemap/mapping/mapper_schema.hpp plus the input: section below); reading,
// writing (--print-config, dumps), range checks, flags and docs/config.md come
// from it. Unknown keys, wrong types and out-of-range values are errors naming
// the file and line.

#include <filesystem>
#include <string>

#include <yaml-cpp/yaml.h>

#include "rescuemap/config/schema.hpp"
#include "rescuemap/mapping/mapper_params.hpp"

namespace rescuemap::app {

// What the map command reads besides the mapper's own parameters.
struct MapInputParams {
  double min_range = 0.0;  // m, drop points closer to the scanner; 0 = off; [0, 1e4]
  double max_range = 0.0;  // m, drop points farther away; 0 = off; [0, 1e4]
  void validate() const;
};

struct MapConfig {
  MapperParams mapper;
  MapInputParams input;
  void validate() const;
};

// The schema of a map profile: MapperParams's keys at the top, input: below.
const config::Schema<MapConfig>& map_config_schema();

// Applies every key present in `node` to `config`; `source` names the file in errors.
// Deprecation warnings (old spellings) go to stderr.
void apply_map_yaml(const YAML::Node& node, MapConfig& config, const std::string& source);
void load_map_profile(const std::filesystem::path& file, MapConfig& config);
void apply_map_yaml_text(const std::string& text, MapConfig& config, const std::string& source);
// A dump's config record: a map profile (map --dump), the same plus a "recording" section
// (serve), or an older serve's whole serve profile (its mapper section is applied).
void apply_dump_config_text(const std::string& text, MapConfig& config, const std::string& source);
// The effective configuration as YAML: every key with unit, range and help as a comment
// (for the defaults this is profiles/map-default.yaml, byte for byte).
std::string map_config_yaml(const MapConfig& config);
// docs/config.md, generated from the schemas (a test checks the committed file).
std::string config_docs_markdown();

}  // namespace rescuemap::app
