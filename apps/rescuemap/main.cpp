// rescuemap: 6D SLAM for rescue robots. Dispatches to one subcommand.

#include <cstdio>
#include <exception>
#include <string>
#include <utility>
#include <vector>

#include <CLI/CLI.hpp>
#include <fmt/core.h>

#include "command.hpp"
#include "rescuemap/core/error.hpp"

int main(int argc, char** argv) {
  using namespace rescuemap::app;
  CLI::App root{"rescuemap: 3D maps for rescue robots from 3D laser scans (6D SLAM).\n"
                "Units are metres, frames right-handed with z up, unless a flag says otherwise."};
  root.require_subcommand(1);
  root.set_version_flag("--version", "rescuemap 0.1.0");

  // One line per subcommand: name, one-line description, the file's add_*_command.
  std::vector<std::pair<CLI::App*, Action>> commands;
  auto add = [&](const char* name, const char* description, Action (*add_command)(CLI::App&)) {
    CLI::App* sub = root.add_subcommand(name, description);
    commands.emplace_back(sub, add_command(*sub));
  };
  (void)add;  // subcommands are registered below
  add("simulate", "Simulate a RoboCup Rescue arena run of the nodding scanner: dataset with ground truth", add_simulate_command);
  add("demo", "The built-in default: simulate the rescue arena, map it with several strategies, print ATE/RPE", add_demo_command);
  add("info", "Describe a point cloud or scan directory: format, points, bounding box, ranges (--json)", add_info_command);
  add("convert", "Convert point clouds (3DTK, PLY, PCD, XYZ, KITTI .bin) and trajectories (TUM, KITTI, bun.conf)", add_convert_command);
  add("eval", "Trajectory errors (ATE/RPE) against a reference, or map quality without one", add_eval_command);
  add("bench-nns", "Nearest-neighbour search benchmark (the thesis's evaluateNNS): build and query times", add_bench_nns_command);
  add("map", "Map a scan sequence (odometry, pairwise, pairwise-iterated, metascan): trajectory, map, report", add_map_command);
  add("register", "Register one cloud onto another with ICP (svd/ortho/quat/dualquat/plane) and print T_target_source", add_register_command);
  add("serve", "Live mapping server: map a run (simulated robot, raw log, dump, scans) and serve it to browsers", add_serve_command);
  add("terrain", "Elevation and traversability grids for a robot (PNG, PGM+YAML, raw, JSON) and an OctoMap", add_terrain_command);

  try {
    root.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int rc = root.exit(e);
    return rc == 0 ? 0 : kExitBadInput;
  }
  try {
    for (auto& [sub, action] : commands)
      if (sub->parsed()) return action();
  } catch (const rescuemap::ParseError& e) {
    fmt::print(stderr, "error: {}\n", e.what());
    return kExitBadInput;
  } catch (const rescuemap::InvalidArgument& e) {
    fmt::print(stderr, "error: {}\n", e.what());
    return kExitBadInput;
  } catch (const std::exception& e) {
    fmt::print(stderr, "error: {}\n", e.what());
    return 1;
  }
  return kExitBadInput;
}
