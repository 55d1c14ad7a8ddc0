// rescuemap simulate: a RoboCup Rescue arena run of the nodding scanner, written
// as a dataset with ground truth (docs/simulator.md).

#include <chrono>
#include <filesystem>
#include <fstream>
#include <memory>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>
#include <fmt/core.h>

#include "command.hpp"
#include "config_flags.hpp"
#include "rescuemap/core/error.hpp"
#include "rescuemap/io/bag/bag_writer.hpp"
#include "rescuemap/io/cloud_io.hpp"
#include "rescuemap/io/pose_io.hpp"
#include "rescuemap/io/raw_log.hpp"
#include "rescuemap/io/trajectory_io.hpp"
#include "rescuemap/sim/robot_run.hpp"
#include "rescuemap/sim/simulation_schema.hpp"
#include "sim_profile.hpp"

namespace rescuemap::app {

namespace {

namespace fs = std::filesystem;

struct SimulateOptions {
  std::string out;
  std::uint64_t seed = 1;
  std::string profile;
  bool ply = false;
  bool raw = true;
  // The profile's settings as flags (config_flags.hpp): --threads and --set KEY=VALUE,
  // parsed and range-checked by simulation_schema(), applied over the profile.
  ConfigFlags<SimulationParams> profile_flags{simulation_schema(), SimulationParams{}};
  int stops = 0;
  bool print_profile = false;
  std::string bag;
};

std::string scan_name(std::size_t i) { return fmt::format("scan{:03d}", i); }

int run_simulate(const SimulateOptions& o) {
  SimulationParams params;
  if (!o.profile.empty()) load_simulation_profile(o.profile, params);
  o.profile_flags.apply(params);
  params.validate();
  if (o.print_profile) {
    fmt::print("{}", simulation_profile_yaml(params));
    return kExitOk;
  }
  if (o.out.empty()) throw InvalidArgument("--out DIR is required");
  if (!o.bag.empty()) (void)bag_write_format_for(o.bag);  // a bad extension before minutes of simulation
  const auto t0 = std::chrono::steady_clock::now();
  const RobotRun run(params, o.seed);
  std::size_t n = run.num_stops();
  if (o.stops > 0) n = std::min(n, static_cast<std::size_t>(o.stops));
  const fs::path dir(o.out);
  fs::create_directories(dir / "truth");

  Trajectory truth, odometry;
  std::vector<RawStop> raw;
  std::size_t points = 0;
  for (std::size_t i = 0; i < n; ++i) {
    RawStop r = run.raw_stop(i);
    const PointCloud cloud = assemble_stop(r).cloud;
    points += cloud.size();
    const Transform T_odom = T_odom_robot(r);
    const std::string name = scan_name(i);
    write_cloud(dir / (name + ".3d"), cloud);
    if (o.ply) write_cloud(dir / (name + ".ply"), cloud);
    write_pose_3dtk(dir / (name + ".pose"), T_odom);
    write_frames(dir / "truth" / (name + ".frames"), {FramesEntry{run.true_pose(i), 1}});
    truth.stamps.push_back(r.stamp);
    truth.poses.push_back(run.true_pose(i));
    truth.names.push_back(name);
    odometry.stamps.push_back(r.stamp);
    odometry.poses.push_back(T_odom);
    odometry.names.push_back(name);
    if (o.raw || !o.bag.empty()) raw.push_back(std::move(r));
  }
  write_tum(dir / "truth.tum", truth);
  write_tum(dir / "odometry.tum", odometry);
  if (o.raw) write_raw_log(dir / "raw.rmlog", raw);
  if (!o.bag.empty()) {
    const BagWriteResult b = write_nodding_bag(o.bag, raw);
    fmt::print("wrote {} ({} messages: /scan LaserScan, /joint_states JointState tilt_joint, /odom Odometry; "
               "clock +{} s)\n",
               o.bag, b.messages, NoddingBagParams{}.clock_offset_s);
  }
  {
    // The effective parameters, so the dataset can be regenerated.
    const std::string yaml = fmt::format("# rescuemap simulate --seed {}\n{}", o.seed, simulation_profile_yaml(params));
    const fs::path tmp = dir / "simulation.yaml.tmp";
    {
      std::ofstream f(tmp, std::ios::binary);
      f << yaml;
      if (!f) throw std::runtime_error("cannot write " + tmp.string());
    }
    fs::rename(tmp, dir / "simulation.yaml");
  }
  const double secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  fmt::print("simulated {} stops ({} points, {} slip events) in {:.2f} s -> {}\n", n, points, run.slip_events(), secs,
             dir.string());
  fmt::print("  scanNNN.3d/.pose (odometry guess, 3DTK frame){}, truth/scanNNN.frames, truth.tum, odometry.tum{}, "
             "simulation.yaml\n",
             o.ply ? ", scanNNN.ply" : "", o.raw ? ", raw.rmlog" : "");
  return kExitOk;
}

}  // namespace

Action add_simulate_command(CLI::App& app) {
  auto o = std::make_shared<SimulateOptions>();
  app.add_option("--out", o->out, "Output directory (created if missing)");
  app.add_option("--seed", o->seed, "Random seed: arena clutter, path jitter, sensor and odometry noise. Same seed, "
                                    "same profile -> byte-identical files")
      ->capture_default_str();
  app.add_option("--profile", o->profile,
                 "YAML profile with simulation parameters (see profiles/sim-default.yaml; omitted keys keep the "
                 "defaults)")
      ->check(CLI::ExistingFile);
  app.add_flag("--ply", o->ply, "Also write each 3D scan as scanNNN.ply (robot frame, metres)");
  app.add_option("--bag", o->bag,
                 "Also write the raw recording as a ROS bag: FILE.bag (ROS 1), FILE.mcap, FILE.db3 or a directory "
                 "(rosbag2 sqlite3 with metadata.yaml); uncompressed. Topics /scan, /joint_states (tilt_joint), "
                 "/odom; stamps are the simulator's + 1000 s (docs/ros.md)");
  app.add_flag("!--no-raw", o->raw, "Do not write the raw 2D log raw.rmlog (about 0.5 MB per stop)");
  o->profile_flags.option(app, "--threads", {"threads"});
  o->profile_flags.set_option(app)->description(
      "KEY=VALUE: set any simulator profile key (docs/config.md, \"Simulator profile\"), e.g. --set "
      "path.loops=2; after --profile and --threads");
  app.add_option("--stops", o->stops, "Simulate only the first N stops (0 = the whole run)")
      ->check(CLI::Range(0, 100000))
      ->capture_default_str();
  app.add_flag("--print-profile", o->print_profile,
               "Print the effective parameters as a YAML profile and exit (defaults if no --profile)");
  app.footer(
      "Writes DIR/scanNNN.3d + scanNNN.pose (3DTK/uos: cm, left-handed; the pose is the noisy odometry + IMU "
      "guess, z = 0), DIR/truth/scanNNN.frames and DIR/truth.tum (ground truth T_world_robot), "
      "DIR/odometry.tum, DIR/raw.rmlog (2D scans, tilt readings, odometry, IMU; `rescuemap map` reads it) and "
      "DIR/simulation.yaml (the effective profile).");
  return [o] { return run_simulate(*o); };
}

}  // namespace rescuemap::app
