#pragma once
// Each subcommand lives in its own file. main.cpp creates the CLI11 subcommand;
// add_<name>_command(sub) declares its flags (with units and defaults in the
// help text) and returns the action to run when that subcommand was chosen.

#include <functional>

#include <CLI/CLI.hpp>

namespace rescuemap::app {

using Action = std::function<int()>;  // returns the process exit code

// Exit codes shared by all subcommands (a stable contract for scripts).
inline constexpr int kExitOk = 0;
inline constexpr int kExitIoFailure = 1;    // the file system failed (cannot create, write, rename)
inline constexpr int kExitBadInput = 2;     // bad input data, bad usage, out-of-range parameter
inline constexpr int kExitNotConverged = 3; // register: ICP did not converge

// One declaration per subcommand (apps/rescuemap/<name>_command.cpp).
Action add_simulate_command(CLI::App& app);
Action add_demo_command(CLI::App& app);
Action add_eval_command(CLI::App& app);
Action add_bench_nns_command(CLI::App& app);
Action add_map_command(CLI::App& app);
Action add_info_command(CLI::App& app);
Action add_convert_command(CLI::App& app);
Action add_register_command(CLI::App& app);
Action add_serve_command(CLI::App& app);
Action add_terrain_command(CLI::App& app);

}  // namespace rescuemap::app
