#include "sim_profile.hpp"

#include <cstdio>

#include "rescuemap/config/yaml.hpp"
#include "rescuemap/io/input_file.hpp"
#include "rescuemap/sim/simulation_schema.hpp"

namespace rescuemap::app {

void parse_simulation_profile(const std::string& text, const std::string& name, SimulationParams& params) {
  const config::ReadResult r = config::read_yaml_text(simulation_schema(), text, params, name);
  for (const std::string& w : r.warnings) std::fprintf(stderr, "warning: %s\n", w.c_str());
  params.validate();
}

void load_simulation_profile(const std::filesystem::path& path, SimulationParams& params) {
  parse_simulation_profile(read_input_file(path), path.string(), params);
}

std::string simulation_profile_yaml(const SimulationParams& params) {
  return config::to_yaml(simulation_schema(), params,
                         "# rescuemap simulator profile (rescuemap simulate --profile FILE). Every key is optional;\n"
                         "# omitted keys keep the built-in defaults (include/rescuemap/sim/simulation_schema.hpp;\n"
                         "# docs/config.md is the table). Metres, seconds, degrees where the key says _deg.\n\n");
}

}  // namespace rescuemap::app
