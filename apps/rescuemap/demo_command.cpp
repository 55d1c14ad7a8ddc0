// rescuemap demo: the built-in default job. Simulates the thesis's evaluation
// arena (SYSTEM.md §8) with ground truth, maps it with several strategies and
// prints their trajectory errors (ATE/RPE) side by side: the thesis's
// "judged by eye" comparison as numbers.

#include <chrono>
#include <filesystem>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>
#include <fmt/core.h>
#include <nlohmann/json.hpp>

#include "command.hpp"
#include "rescuemap/io/atomic_file.hpp"
#include "rescuemap/core/error.hpp"
#include "rescuemap/eval/trajectory_error.hpp"
#include "rescuemap/io/cloud_io.hpp"
#include "rescuemap/io/io_error.hpp"
#include "rescuemap/io/top_view.hpp"
#include "rescuemap/io/trajectory_io.hpp"
#include "rescuemap/mapping/mapper.hpp"
#include "rescuemap/sim/robot_run.hpp"
#include "config_flags.hpp"
#include "rescuemap/config/yaml.hpp"
#include "rescuemap/io/input_file.hpp"
#include "rescuemap/mapping/mapper_schema.hpp"
#include "sim_profile.hpp"

namespace rescuemap::app {

extern const char* const kDemoProfileYaml;  // profiles/demo.yaml (demo_profile.cpp, generated)

namespace {

namespace fs = std::filesystem;
using nlohmann::json;

// profiles/demo.yaml as the mapper's defaults of the demo.
MapperParams demo_mapper_defaults() {
  MapperParams m;
  config::read_yaml_text(mapper_schema(), kDemoProfileYaml, m, "profiles/demo.yaml (compiled in)");
  return m;
}

struct DemoOptions {
  std::string out = "out/demo";
  std::uint64_t seed = 1;
  std::string report;
  std::string profile;
  std::vector<std::string> strategies = {"odometry", "pairwise", "metascan"};
  std::string map_profile;  // replaces the shipped profiles/demo.yaml
  // The mapper's settings: the shipped profiles/demo.yaml (compiled in) < --map-profile < flags.
  ConfigFlags<MapperParams> mapper_flags{mapper_schema(), demo_mapper_defaults()};
  int stops = 0;
  bool maps = true;
};

double seconds_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

struct StrategyResult {
  std::string name;
  TrajectoryErrorResult error;
  std::size_t accepted = 0;
  double time_s = 0.0;
  std::size_t map_points = 0;
  std::size_t fiducials_seen = 0;
};

int run_demo(const DemoOptions& o) {
  const auto t_start = std::chrono::steady_clock::now();
  MapperParams base = o.mapper_flags.defaults();
  if (!o.map_profile.empty()) {
    base = MapperParams{};
    const config::ReadResult rr =
        config::read_yaml_text(mapper_schema(), read_input_file(o.map_profile), base, o.map_profile);
    for (const std::string& w : rr.warnings) fmt::print(stderr, "warning: {}\n", w);
  }
  o.mapper_flags.apply(base);
  config::check(mapper_schema(), base);
  base.validate();
  SimulationParams sim;
  if (!o.profile.empty()) load_simulation_profile(o.profile, sim);
  sim.threads = base.threads;  // one --threads for the ray casting and the mapper
  sim.validate();
  std::vector<Strategy> strategies;
  for (const std::string& s : o.strategies) strategies.push_back(strategy_from_name(s));
  if (strategies.empty()) throw InvalidArgument("--strategies: give at least one strategy");

  // 1. Simulate.
  const fs::path dir(o.out);
  fs::create_directories(dir);
  const RobotRun run(sim, o.seed);
  std::size_t n = run.num_stops();
  if (o.stops > 0) n = std::min(n, static_cast<std::size_t>(o.stops));
  if (n < 3) throw InvalidArgument("--stops: need at least 3 stops for the trajectory errors");
  std::vector<SimulatedStop> stops;
  stops.reserve(n);
  std::size_t points = 0;
  for (std::size_t i = 0; i < n; ++i) {
    stops.push_back(run.stop(i));
    points += stops.back().cloud.size();
  }
  const double t_sim = seconds_since(t_start);
  fmt::print("simulated {} stops of the default arena (seed {}): {} points, {} slip events, {:.1f} s\n", n, o.seed,
             points, run.slip_events(), t_sim);

  std::vector<Transform> truth;
  Trajectory truth_traj;
  for (const SimulatedStop& s : stops) {
    truth.push_back(s.T_world_robot_true);
    truth_traj.stamps.push_back(s.stamp);
    truth_traj.poses.push_back(s.T_world_robot_true);
  }
  write_tum(dir / "truth.tum", truth_traj);

  // 2. Map with each strategy, 3. compare with the ground truth.
  TrajectoryErrorParams ep;
  ep.alignment = Alignment::kSe3;
  std::vector<StrategyResult> results;
  for (Strategy strategy : strategies) {
    const auto t0 = std::chrono::steady_clock::now();
    MapperParams mp = base;
    mp.strategy = strategy;
    Mapper mapper(mp);
    for (const SimulatedStop& s : stops) mapper.add_scan(ScanInput{s.cloud, s.T_odom_robot, s.stamp});
    mapper.finish();
    StrategyResult r;
    r.name = strategy_name(strategy);
    r.time_s = seconds_since(t0);
    std::vector<Transform> est;
    Trajectory traj;
    for (std::size_t i = 0; i < n; ++i) {
      est.push_back(mapper.pose(static_cast<int>(i)));
      traj.stamps.push_back(stops[i].stamp);
      traj.poses.push_back(est.back());
    }
    for (const ScanReport& rep : mapper.reports()) r.accepted += rep.accepted ? 1 : 0;
    r.error = trajectory_error(est, truth, associate_by_index(n, n), ep);
    // The map in the world frame (through the ATE alignment) for the fiducial score.
    const std::span<const Point3f> map = mapper.map_points();
    r.map_points = map.size();
    PointCloud map_world;
    map_world.points.assign(map.begin(), map.end());
    transform_in_place(r.error.T_reference_estimate, map_world.points);
    r.fiducials_seen = score_fiducials(run.arena(), map_world).seen;
    write_tum(dir / ("trajectory_" + r.name + ".tum"), traj);
    if (o.maps && !map_world.empty()) {
      write_cloud(dir / ("map_" + r.name + ".ply"), map_world);
      TopViewOptions tv;
      tv.z_max = 1.5;  // above the walls there is nothing but the second level
      std::vector<Transform> aligned;
      for (const Transform& T : est) aligned.push_back(r.error.T_reference_estimate * T);
      write_top_view_png(dir / ("map_" + r.name + ".png"), map_world.points, aligned, tv);
    }
    results.push_back(std::move(r));
  }

  const double total = seconds_since(t_start);
  fmt::print("\n{:<18} {:>10} {:>10} {:>10} {:>12} {:>12} {:>9} {:>9} {:>8}\n", "strategy", "ATE rmse", "ATE max",
             "rot rmse", "RPE trans", "RPE rot", "accepted", "fiducial", "time");
  fmt::print("{:<18} {:>10} {:>10} {:>10} {:>12} {:>12} {:>9} {:>9} {:>8}\n", "", "[m]", "[m]", "[deg]", "rmse [m]",
             "rmse [deg]", "scans", "seen", "[s]");
  for (const StrategyResult& r : results)
    fmt::print("{:<18} {:>10.4f} {:>10.4f} {:>10.3f} {:>12.4f} {:>12.3f} {:>5}/{:<3} {:>5}/{:<3} {:>8.1f}\n", r.name,
               r.error.ate_trans.rmse, r.error.ate_trans.max, r.error.ate_rot.rmse, r.error.rpe_trans.rmse,
               r.error.rpe_rot.rmse, r.accepted, n, r.fiducials_seen, run.arena().fiducials.size(), r.time_s);
  fmt::print("\nATE after SE(3) alignment onto the ground truth; RPE between consecutive stops. Total {:.1f} s.\n"
             "Maps and top views: {}/map_<strategy>.ply/.png\n",
             total, dir.string());

  json report;
  report["seed"] = o.seed;
  report["stops"] = n;
  report["points"] = points;
  report["slip_events"] = run.slip_events();
  report["fiducials"] = run.arena().fiducials.size();
  report["simulate_time_s"] = t_sim;
  report["mapper"] = {{"voxel_m", base.voxel.size},
                      {"max_dist_m", base.icp.max_dist},
                      {"shrink", base.icp.shrink},
                      {"min_dist_m", base.icp.min_dist},
                      {"max_iterations", base.icp.max_iterations},
                      {"max_turn_deg", base.rejection.max_jump_rotation_deg},
                      {"sparse_min_dist_m", base.sparse_map.min_dist},
                      {"threads", base.threads}};
  json js = json::object();
  for (const StrategyResult& r : results) {
    js[r.name] = {{"name", r.name},
                  {"ate_rmse_m", r.error.ate_trans.rmse},
                  {"ate_mean_m", r.error.ate_trans.mean},
                  {"ate_max_m", r.error.ate_trans.max},
                  {"rot_rmse_deg", r.error.ate_rot.rmse},
                  {"rot_max_deg", r.error.ate_rot.max},
                  {"rpe_trans_rmse_m", r.error.rpe_trans.rmse},
                  {"rpe_rot_rmse_deg", r.error.rpe_rot.rmse},
                  {"accepted_scans", r.accepted},
                  {"map_points", r.map_points},
                  {"fiducials_seen", r.fiducials_seen},
                  {"time_s", r.time_s}};
  }
  report["strategies"] = js;
  report["time_s"] = seconds_since(t_start);
  const fs::path report_path = o.report.empty() ? dir / "report.json" : fs::path(o.report);
  if (report_path.has_parent_path()) fs::create_directories(report_path.parent_path());
  write_file_atomic(report_path, report.dump(2) + "\n");
  fmt::print("Report: {}\n", report_path.string());
  return kExitOk;
}

}  // namespace

Action add_demo_command(CLI::App& app) {
  auto o = std::make_shared<DemoOptions>();
  app.add_option("--out", o->out, "Output directory: truth.tum, trajectory_<strategy>.tum, map_<strategy>.ply/.png")
      ->capture_default_str();
  app.add_option("--seed", o->seed, "Simulation seed (arena clutter, path, sensor and odometry noise)")
      ->capture_default_str();
  app.add_option("--report", o->report, "JSON report: strategies.<name>.ate_rmse_m / rot_rmse_deg / ..., time_s "
                                        "(default: OUT/report.json)");
  app.add_option("--profile", o->profile, "YAML simulation profile (profiles/sim-default.yaml lists every key)")
      ->check(CLI::ExistingFile);
  app.add_option("--strategies", o->strategies, "Strategies to compare: odometry, pairwise, pairwise-iterated, metascan")
      ->delimiter(',')
      ->capture_default_str();
  app.add_option("--map-profile", o->map_profile,
                 "YAML map profile for the strategies, replacing the shipped profiles/demo.yaml (the keys of "
                 "profiles/map-default.yaml; docs/config.md)")
      ->check(CLI::ExistingFile);
  // The mapper flags are profile keys: help, unit, range and default (the shipped demo profile's) from the schema.
  ConfigFlags<MapperParams>& f = o->mapper_flags;
  f.option(app, "--voxel", {"voxel.size"});
  f.option(app, "--max-dist", {"icp.max_dist"});
  f.option(app, "--shrink", {"icp.shrink"});
  f.option(app, "--min-dist", {"icp.min_dist"});
  f.option(app, "--max-turn", {"rejection.max_jump_rotation_deg"},
           "odometry rotation between consecutive stops above which a scan is rejected as a glitch. " +
               f.describe("rejection.max_jump_rotation_deg"));
  f.option(app, "--iterations", {"icp.max_iterations"});
  f.option(app, "--sparse-min-dist", {"sparse_map.min_dist"});
  f.option(app, "--threads", {"threads"}, "threads for ray casting and the mapper. " + f.describe("threads"));
  f.set_option(app);
  app.add_option("--stops", o->stops, "Use only the first N stops (0 = the whole run, one loop and a bit)")
      ->check(CLI::Range(0, 100000))
      ->capture_default_str();
  app.add_flag("!--no-maps", o->maps, "Do not write the map PLY files and top-view PNGs");
  return [o] { return run_demo(*o); };
}

}  // namespace rescuemap::app
