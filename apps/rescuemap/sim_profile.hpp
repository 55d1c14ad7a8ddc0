#pragma once
// YAML profiles for the simulator (`rescuemap simulate --profile`, `rescuemap demo`).
// Every key is optional; defaults live only in the parameter structs. Keys are
// the struct fields (mount angles in degrees: roll_deg, pitch_deg, yaw_deg).
// Unknown keys and malformed values are ParseErrors naming the file and line.

#include <filesystem>
#include <string>

#include "rescuemap/sim/simulation_params.hpp"

namespace rescuemap::app {

// Applies the profile's keys on top of `params` (then validates).
void load_simulation_profile(const std::filesystem::path& path, SimulationParams& params);
void parse_simulation_profile(const std::string& text, const std::string& name, SimulationParams& params);
// All parameters as a profile (the shipped profiles/sim-default.yaml is this for the defaults).
std::string simulation_profile_yaml(const SimulationParams& params);

}  // namespace rescuemap::app
