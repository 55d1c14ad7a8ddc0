// `rescuemap map INPUT`: maps a sequence of 3D scans (SYSTEM.md §5-7, issue 5).
//
// A thin binding: the input is any scan source of the library (pipeline/sources.hpp:
// a 3DTK directory, numbered or time-stamped clouds with --poses, a Stanford
// bun.conf, a ROS bag, a raw log, or a dump written by --dump for playback: same
// parameters and threads give bit-identical poses), mapped by a mapping session at
// maximum pace (pipeline/mapping_session.hpp); this file turns flags into options
// and the finished Mapper into the outputs and the report.

#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <functional>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>
#include <fmt/core.h>
#include <nlohmann/json.hpp>

#include "bag_input.hpp"
#include "command.hpp"
#include "input_flags.hpp"
#include "config_flags.hpp"
#include "map_config.hpp"
#include "rescuemap/core/error.hpp"
#include "rescuemap/io/bag/bag_reader.hpp"
#include "rescuemap/io/cloud_io.hpp"
#include "rescuemap/io/atomic_file.hpp"
#include "rescuemap/io/dump.hpp"
#include "rescuemap/io/io_error.hpp"
#include "rescuemap/io/pose_io.hpp"
#include "rescuemap/io/scan_directory.hpp"
#include "rescuemap/io/raw_log.hpp"
#include "rescuemap/io/top_view.hpp"
#include "rescuemap/io/trajectory_io.hpp"
#include "rescuemap/mapping/mapper.hpp"
#include "rescuemap/mapping/sparse_point_map.hpp"
#include "rescuemap/pipeline/map_builder.hpp"
#include "rescuemap/pipeline/mapping_session.hpp"
#include "rescuemap/pipeline/origin_shift.hpp"
#include "rescuemap/pipeline/sources.hpp"

namespace rescuemap::app {

namespace {

namespace fs = std::filesystem;
using json = nlohmann::json;

// The progress line on stderr (a terminal, or --progress).
class ProgressLine final : public pipeline::SessionObserver {
 public:
  explicit ProgressLine(std::chrono::steady_clock::time_point t0) : t0_(t0) {}
  void on_start(const std::string&, std::size_t scans) override { total_ = scans; }
  void on_scan(const ScanReport& r, const PointCloud&, const Transform&) override {
    ++done_;
    const double elapsed = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0_).count();
    const double per = elapsed / static_cast<double>(done_);
    std::fprintf(stderr, "\rscan %zu of %zu  %zu points  %.0f ms  ETA %.1f s  %s   ", done_, total_, r.points,
                 r.time_ms, per * static_cast<double>(total_ > done_ ? total_ - done_ : 0), r.accepted ? "" : "rejected");
    std::fflush(stderr);
  }
  void on_finish() override { std::fputc('\n', stderr); }

 private:
  std::chrono::steady_clock::time_point t0_;
  std::size_t total_ = 0, done_ = 0;
};

json pose_json(const Transform& T) {
  json a = json::array();
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c) a.push_back(T.matrix()(r, c));
  return a;
}

// Temp file + fsync + rename, with the errno text on failure (rescuemap/io/atomic_file.hpp).
void write_text_atomic(const fs::path& path, const std::string& text) { write_file_atomic(path, text); }

std::string csv_field(const std::string& s) {
  if (s.find_first_of(",\"\n") == std::string::npos) return s;
  std::string q = "\"";
  for (char c : s) q += c == '"' ? std::string("\"\"") : std::string(1, c);
  return q + "\"";
}

struct MapCli {
  std::string input;
  std::string profile;
  bool print_config = false;
  bool config_docs = false;
  int start = -1, end = -1;
  BagCli bag;
  std::string poses;
  bool no_poses = false;
  double sparse = 0.0;
  // The configuration flags, bound to the profile's keys (config_flags.hpp).
  ConfigFlags<MapConfig> config_flags{map_config_schema(), MapConfig{}};
  std::string trajectory, kitti, report, csv, map, top_view, dump, out_dir = ".";
  double map_sparse = 0.0;
  bool frames = false, progress = false, quiet = false, map_rejected = false;
  std::vector<int> relative;
  std::vector<int> top_view_size;
  InputFormatFlags format;
  // Which flags were given (CLI flags override the profile).
  std::map<std::string, CLI::Option*> opt;
  bool given(const std::string& name) const {
    auto it = opt.find(name);
    return it != opt.end() && it->second->count() > 0;
  }
};

MapConfig effective_config(const MapCli& cli, const std::optional<DumpContents>& dump) {
  MapConfig c;
  // Precedence: struct defaults < the dump's recorded profile < --profile < flags.
  if (dump && !dump->config_yaml.empty()) apply_dump_config_text(dump->config_yaml, c, dump->file.string() + " (config)");
  if (!cli.profile.empty()) load_map_profile(cli.profile, c);
  MapperParams& m = c.mapper;
  // --sparse D is two keys: sparse_map.enabled = D > 0, sparse_map.min_dist = D.
  if (cli.given("--sparse")) {
    m.sparse_map.enabled = cli.sparse > 0.0;
    if (cli.sparse > 0.0) m.sparse_map.min_dist = cli.sparse;
  }
  cli.config_flags.apply(c);
  c.validate();
  return c;
}

// Where the scans come from: the library's one source for every input kind
// (pipeline/sources.hpp), with the map profile's range filter and the format flags.
pipeline::SourceOptions source_options(const MapCli& cli, const MapInputParams& in) {
  pipeline::SourceOptions o;
  o.start = cli.start;
  o.end = cli.end;
  o.poses = cli.poses;
  o.ignore_poses = cli.no_poses;
  o.pose_rule = pipeline::PoseRule::kOdometry;  // a mapper starts from the odometry
  o.load.min_range = in.min_range;
  o.load.max_range = in.max_range;
  ReadOptions ro;
  cli.format.apply(ro);
  o.load.columns = ro.columns;
  o.load.bin_layout = ro.bin_layout;
  o.bag = cli.bag.params();
  return o;
}

int run_map(const MapCli& cli) {
  const auto t_start = std::chrono::steady_clock::now();
  // The dump's profile is part of the effective configuration, so peek at it first.
  std::optional<DumpContents> dump_peek;
  if (!cli.input.empty() && is_dump(cli.input)) dump_peek = read_dump(cli.input);
  const MapConfig config = effective_config(cli, dump_peek);
  const std::string config_yaml = map_config_yaml(config);
  if (cli.print_config) {
    std::fputs(config_yaml.c_str(), stdout);
    return kExitOk;
  }
  if (cli.input.empty()) throw InvalidArgument("map: INPUT is required (a scan directory or a dump)");

  std::unique_ptr<pipeline::ScanSource> source = pipeline::open_scan_source(cli.input, source_options(cli, config.input));
  if (source->size() == 0) throw ParseError(cli.input, ParseError::Where::kNone, 0, "no scans in the selected range");
  const pipeline::ScanSource& src = *source;  // the session owns it from here on

  // `map` is a mapping session at maximum pace, with the dump sink when asked for.
  Mapper mapper(config.mapper);
  pipeline::SessionParams sp;
  sp.dump_dir = cli.dump;
  sp.resume = false;  // a new recording (serve resumes; map plays dumps back instead)
  sp.config_yaml = config_yaml;
  ProgressLine progress(t_start);
  if (cli.progress || (!cli.quiet && ::isatty(::fileno(stderr)))) sp.observers.push_back(&progress);
  pipeline::MappingSession session(std::move(source), pipeline::borrow_mapper(mapper), sp);
  pipeline::SessionResult result;
  try {
    result = session.run();
  } catch (const InvalidArgument& e) {
    throw InvalidArgument(cli.input + ": " + e.what());
  }
  const std::vector<std::string>& names = result.names;
  const Eigen::Vector3d origin = src.origin();
  const int n = static_cast<int>(mapper.num_scans());
  // Georeferenced input: poses back into the file's frame (pipeline/origin_shift.hpp).
  auto pose = [&](int i) { return pipeline::shift_pose_out_of_origin(mapper.pose(i), origin); };
  auto odometry = [&](int i) { return pipeline::shift_pose_out_of_origin(mapper.odometry(i), origin); };
  const double total_ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t_start).count();

  // Playback: compare with the poses the recorded run ended with.
  json playback;
  if (dump_peek && !dump_peek->pose_updates.empty() && cli.start < 0 && cli.end < 0) {
    std::vector<std::optional<Transform>> recorded(static_cast<std::size_t>(n));
    for (const DumpPoses& u : dump_peek->pose_updates)
      for (const auto& [i, T] : u.poses)
        if (i >= 0 && i < n) recorded[static_cast<std::size_t>(i)] = T;
    int compared = 0, identical = 0;
    double max_diff = 0.0;
    for (int i = 0; i < n; ++i) {
      if (!recorded[static_cast<std::size_t>(i)]) continue;
      ++compared;
      const Eigen::Matrix4d d = recorded[static_cast<std::size_t>(i)]->matrix() - mapper.pose(i).matrix();
      double m = 0.0;
      for (int r = 0; r < 4; ++r)
        for (int c = 0; c < 4; ++c) m = std::max(m, std::abs(d(r, c)));
      identical += m == 0.0 ? 1 : 0;
      max_diff = std::max(max_diff, m);
    }
    playback = {{"compared", compared}, {"bit_identical", identical}, {"max_abs_difference", max_diff},
                {"recorded_complete", dump_peek->complete}};
    if (!cli.quiet)
      std::fprintf(stderr, "playback: %d of %d poses bit-identical to the recorded run (max difference %.3g)%s\n",
                   identical, compared, max_diff, dump_peek->complete ? "" : "; the dump was cut short");
  }

  Trajectory traj;
  std::vector<Transform> poses;
  std::vector<bool> rejected;
  int n_rejected = 0;
  for (int i = 0; i < n; ++i) {
    const ScanReport& r = mapper.reports()[static_cast<std::size_t>(i)];
    traj.stamps.push_back(mapper.stamp(i));
    traj.poses.push_back(pose(i));
    poses.push_back(mapper.pose(i));  // the mapper's frame, as the map points below (top view)
    rejected.push_back(!r.accepted);
    n_rejected += r.accepted ? 0 : 1;
  }
  if (!cli.trajectory.empty()) write_tum(cli.trajectory, traj);
  if (!cli.kitti.empty()) write_kitti(cli.kitti, traj);
  if (cli.frames) {
    fs::create_directories(cli.out_dir);
    for (int i = 0; i < n; ++i) {
      // 3DTK AlgoType: 1 ICP for a registered scan, 2 ICPINACTIVE for a rejected one.
      const int type = rejected[static_cast<std::size_t>(i)] ? 2 : 1;
      write_frames(fs::path(cli.out_dir) / (names[static_cast<std::size_t>(i)] + ".frames"),
                   {FramesEntry{odometry(i), type}, FramesEntry{pose(i), type}});
    }
  }
  std::size_t map_points = 0;
  if (!cli.map.empty() || !cli.top_view.empty()) {
    // The full-resolution scans at their final poses (optionally thinned by a sparse map).
    std::optional<SparsePointMap> thin;
    if (cli.map_sparse > 0.0) thin.emplace(cli.map_sparse);
    PointCloud merged;
    for (int i = 0; i < n; ++i) {
      if (rejected[static_cast<std::size_t>(i)] && !cli.map_rejected) continue;
      PointCloud moved = transformed(mapper.scan_cloud(i), mapper.pose(i));
      if (thin) {
        thin->insert(moved.points, config.mapper.threads);
      } else {
        merged.points.insert(merged.points.end(), moved.points.begin(), moved.points.end());
      }
    }
    if (thin) merged.points.assign(thin->points().begin(), thin->points().end());
    map_points = merged.size();
    // Georeferenced input keeps its double coordinates: written as origin + points (io/cloud_io.hpp).
    if (!cli.map.empty()) write_cloud(cli.map, PreciseCloud{merged, origin, {}});
    if (!cli.top_view.empty()) {
      TopViewOptions tv;
      tv.rejected = rejected;
      if (cli.top_view_size.size() == 2) {
        tv.width = cli.top_view_size[0];
        tv.height = cli.top_view_size[1];
      }
      write_top_view_png(cli.top_view, merged.points, poses, tv);
    }
  }

  json rep;
  rep["strategy"] = strategy_name(config.mapper.strategy);
  rep["input"] = cli.input;
  rep["input_kind"] = src.kind();
  if (src.bag() != nullptr) rep["bag"] = bag_scan_set_json(*src.bag());
  if (!origin.isZero()) rep["origin"] = {origin.x(), origin.y(), origin.z()};
  rep["threads"] = config.mapper.threads;
  rep["total_time_ms"] = total_ms;
  rep["mapping_time_ms"] = 0.0;
  double mapping_ms = 0.0;
  rep["scans"] = json::array();
  for (int i = 0; i < n; ++i) {
    const ScanReport& r = mapper.reports()[static_cast<std::size_t>(i)];
    mapping_ms += r.time_ms;
    rep["scans"].push_back({{"index", r.index},
                            {"name", names[static_cast<std::size_t>(i)]},
                            {"accepted", r.accepted},
                            {"reason", r.reason},
                            {"iterations", r.iterations},
                            {"converged", r.converged},
                            {"rmse", r.rmse},
                            {"inlier_ratio", r.inlier_ratio},
                            {"time_ms", r.time_ms},
                            {"reduce_ms", r.reduce_ms},
                            {"register_ms", r.register_ms},
                            {"merge_ms", r.merge_ms},
                            {"loop_ms", r.loop_ms},
                            {"loop_correct_ms", r.loop_correct_ms},
                            {"loop_apply_ms", r.loop_apply_ms},
                            {"loop_wait_ms", r.loop_wait_ms},
                            {"loop_edges", r.loop_edges},
                            {"loop_closed", r.loop_closed},
                            {"start", r.start},
                            {"points", r.points},
                            {"reduced_points", r.reduced_points},
                            {"voxel_size", r.voxel_size},
                            {"max_dist", r.max_dist},
                            {"target_points", r.target_points},
                            {"crop_fallbacks", r.crop_fallbacks},
                            {"stamp", r.stamp},
                            {"T_map_scan", pose_json(pose(i))}});
  }
  rep["mapping_time_ms"] = mapping_ms;
  rep["accepted"] = n - n_rejected;
  rep["rejected"] = n_rejected;
  rep["pose_version"] = mapper.pose_version();
  rep["passes"] = mapper.passes();
  {
    const RelaxSummary& rs = mapper.relax_summary();
    rep["relax"] = {{"ran", rs.ran},           {"loop_candidates", rs.loop_candidates},
                    {"loop_edges", rs.loop_edges}, {"outlier_edges", rs.outlier_edges}, {"iterations", rs.iterations},
                    {"converged", rs.converged}, {"initial_error", rs.initial_error},
                    {"final_error", rs.final_error}, {"time_ms", rs.time_ms}};
    rep["relax"]["rounds"] = rs.rounds;
    rep["relax"]["outlier_bound_m"] = rs.outlier_bound_m;
    if (rs.ran && !cli.quiet)
      std::printf("relaxation: %d rounds, %d links of %d candidates, %d outlier edges, error %.4g -> %.4g in %d "
                  "iterations, %.0f ms\n",
                  rs.rounds, rs.loop_edges, rs.loop_candidates, rs.outlier_edges, rs.initial_error, rs.final_error,
                  rs.iterations, rs.time_ms);
    json events = json::array();
    int accepted_edges = 0;
    for (const LoopEvent& e : mapper.loop_events()) {
      events.push_back({{"i", e.i}, {"j", e.j}, {"source", e.source}, {"outcome", e.outcome},
                        {"inlier_ratio", e.inlier_ratio}, {"rmse", e.rmse}, {"correction_m", e.correction_m},
                        {"correction_deg", e.correction_deg}});
      if (!e.note.empty()) events.back()["note"] = e.note;
      accepted_edges += e.outcome.rfind("accepted", 0) == 0;
    }
    rep["loop"] = {{"closures", mapper.loop_closures()}, {"candidates", events.size()}, {"events", events}};
    if (!cli.quiet && config.mapper.loop.enabled)
      std::printf("loop closing: %d corrections, %d loop edges accepted of %zu candidates\n", mapper.loop_closures(),
                  accepted_edges, events.size());
  }
  rep["metascan_points"] = mapper.map_points().size();
  rep["map_points"] = map_points;
  if (!playback.is_null()) rep["playback"] = playback;
  if (cli.relative.size() == 2) {
    const int a = cli.relative[0], b = cli.relative[1];
    if (a < 0 || b < 0 || a >= n || b >= n)
      throw InvalidArgument(fmt::format("--relative {} {}: scan indices must be in [0, {}]", a, b, n - 1));
    const Transform T_a_b = pose(a).inverse() * pose(b);
    const Transform O_a_b = odometry(a).inverse() * odometry(b);
    rep["relative"] = {{"from", a}, {"to", b}, {"T_from_to", pose_json(T_a_b)},
                       {"distance_m", translation_norm(T_a_b)},
                       {"rotation_deg", rotation_angle(T_a_b) * 180.0 / M_PI},
                       {"odometry_distance_m", translation_norm(O_a_b)}};
    if (!cli.quiet)
      std::printf("scan %d relative to scan %d: %.3f m, %.2f deg (odometry: %.3f m)\n", b, a,
                  translation_norm(T_a_b), rotation_angle(T_a_b) * 180.0 / M_PI, translation_norm(O_a_b));
  }
  if (!cli.report.empty()) write_text_atomic(cli.report, rep.dump(2) + "\n");
  if (!cli.csv.empty()) {
    std::string csv = "index,name,accepted,reason,iterations,converged,rmse,inlier_ratio,time_ms,points\n";
    for (int i = 0; i < n; ++i) {
      const ScanReport& r = mapper.reports()[static_cast<std::size_t>(i)];
      csv += fmt::format("{},{},{},{},{},{},{:.6g},{:.6g},{:.3f},{}\n", r.index,
                         csv_field(names[static_cast<std::size_t>(i)]), r.accepted ? 1 : 0, csv_field(r.reason),
                         r.iterations, r.converged ? 1 : 0, r.rmse, r.inlier_ratio, r.time_ms, r.points);
    }
    write_text_atomic(cli.csv, csv);
  }
  if (!cli.quiet)
    std::printf("%s: %d scans (%d rejected), %.0f ms mapping, %.0f ms total, %zu metascan points\n",
                strategy_name(config.mapper.strategy).c_str(), n, n_rejected, mapping_ms, total_ms,
                mapper.map_points().size());
  return kExitOk;
}

}  // namespace

Action add_map_command(CLI::App& sub) {
  auto cli = std::make_shared<MapCli>();
  MapCli& c = *cli;
  sub.footer(
      "Configuration precedence: parameter defaults < the dump's recorded profile (playback) < --profile < flags.\n"
      "Units: metres, degrees where a flag says deg. Trajectories are T_map_scan, right-handed, z up.\n"
      "Example: rescuemap map ../shared/data/hannover1_scans000-065 --strategy metascan --trajectory h.tum "
      "--report h.json --map h.ply");
  sub.add_option("INPUT", c.input,
                 "scan directory (3DTK scanNNN.3d/.asc + .pose/.frames, numbered .ply/.pcd/.bin), a dump "
                 "directory written by --dump, or a ROS bag (.bag .db3 .mcap, rosbag2 directory; see docs/ros.md)");
  add_bag_flags(sub, c.bag);
  sub.add_option("--profile", c.profile, "YAML profile (see profiles/map-default.yaml); flags override it")
      ->check(CLI::ExistingFile);
  sub.add_flag("--print-config", c.print_config, "print the effective configuration as YAML and exit");
  // Every configuration flag is a profile key (or two): name, unit, range and the default in
  // its help come from the schema and the parameter structs, so they cannot drift.
  auto& f = c.config_flags;
  const TopViewOptions dtv;
  f.option(sub, "--strategy", {"strategy"});
  f.option(sub, "--threads", {"threads"});
  sub.add_option("--start", c.start, "first scan number (inclusive, like 3DTK -s; default: first)");
  sub.add_option("--end", c.end, "last scan number (inclusive, like 3DTK -e; default: last)");
  sub.add_option("--poses", c.poses,
                 "trajectory with the initial poses (TUM, KITTI, or a Stanford bun.conf, whose order and names "
                 "then define the sequence): scan N gets the pose stamped N, else a time-stamped name the pose "
                 "of its time, else the i-th pose if the counts agree (docs/io.md, \"Scan sources\"); default: "
                 "scanNNN.pose, else the last line of "
                 "scanNNN.frames, else identity");
  sub.add_flag("--no-poses", c.no_poses, "ignore every initial pose (all identity)");
  f.option(sub, "--filter-range", {"input.min_range", "input.max_range"},
           "MIN MAX: keep points with MIN <= range <= MAX; 3dtk_dat wants 0.48 30. " + f.describe("input.min_range") +
               "; " + f.describe("input.max_range"));
  f.option(sub, "--voxel", {"voxel.size"});
  c.opt["--sparse"] = sub.add_option("--sparse", c.sparse,
                                     "D: sparse_map.min_dist = D and sparse_map.enabled = (D > 0); 0 = keep every "
                                     "point. " + f.describe("sparse_map.min_dist"));
  f.option(sub, "--max-dist", {"icp.max_dist"});
  f.option(sub, "--shrink", {"icp.shrink"});
  f.option(sub, "--min-dist", {"icp.min_dist"});
  f.option(sub, "--max-iter", {"icp.max_iterations"});
  f.option(sub, "--epsilon", {"icp.epsilon"});
  f.option(sub, "--minimizer", {"icp.minimizer"});
  f.option(sub, "--min-inlier-ratio", {"rejection.min_inlier_ratio"});
  f.option(sub, "--metascan-backend", {"metascan_backend"});
  f.flag(sub, "--relax,!--no-relax", "relax.enabled",
         "global relaxation at the end (LUM-style: links between overlapping scans, registered anew each round, "
         "pose-graph LM on SE(3), first scan fixed). " + f.describe("relax.enabled"));
  f.option(sub, "--link-dist", {"relax.link_dist"});
  f.flag(sub, "--loop,!--no-loop", "loop.enabled",
         "online loop closing while mapping (metascan, pairwise): candidates by position within a radius that "
         "grows with the drift, and by Scan Context; verified, checked for consistency, then the error is "
         "distributed and the graph relaxed. " + f.describe("loop.enabled"));
  f.option(sub, "--max-jump", {"rejection.max_jump_translation", "rejection.max_jump_rotation_deg"},
           "M DEG: reject a scan whose odometry step exceeds M metres or DEG degrees. " +
               f.describe("rejection.max_jump_translation") + "; " + f.describe("rejection.max_jump_rotation_deg"));
  f.set_option(sub);
  sub.add_option("--trajectory", c.trajectory, "write the TUM trajectory (stamp = scan number unless the input "
                                               "has stamps)");
  sub.add_option("--kitti", c.kitti, "write the KITTI trajectory (3x4 per line)");
  sub.add_option("--report", c.report, "write the per-scan report as JSON");
  sub.add_option("--csv", c.csv, "write the per-scan report as CSV");
  sub.add_option("--map", c.map, "write the merged map (.ply, .pcd, .xyz, .3d by extension)");
  sub.add_option("--map-sparse", c.map_sparse, "thin the written map with a sparse point map of this d_min (m); 0 "
                                               "= every point (default " + fmt::format("{}", c.map_sparse) + ")");
  sub.add_flag("--map-rejected", c.map_rejected, "include rejected scans (at their odometry pose) in --map");
  sub.add_option("--top-view", c.top_view, "write a top view PNG of the map with the trajectory");
  sub.add_option("--top-view-size", c.top_view_size, fmt::format("W H: largest top view size in pixels, [64, 16384] each "
                                                                 "(default {} {})",
                                                                 dtv.width, dtv.height))
      ->expected(2);
  sub.add_flag("--frames", c.frames, "write 3DTK scanNNN.frames files (odometry, then final pose) into --out");
  sub.add_option("--out", c.out_dir, "directory for --frames (default .)");
  sub.add_option("--dump", c.dump, "record every scan and pose change into this directory (playback: rescuemap map "
                                   "DIR)");
  sub.add_option("--relative", c.relative, "A B: report the pose of scan B relative to scan A (sequence indices)")
      ->expected(2);
  sub.add_flag("--progress", c.progress, "progress line on stderr even when it is not a terminal");
  sub.add_flag("--quiet", c.quiet, "no summary or progress output");
  c.format.add_to(sub);
  // Hidden: writes docs/config.md (generated from the schemas; a test compares the committed file).
  sub.add_flag("--config-docs", c.config_docs, "print docs/config.md (the configuration reference) and exit")
      ->group("");
  return [cli] {
    if (cli->config_docs) {
      std::fputs(config_docs_markdown().c_str(), stdout);
      return kExitOk;
    }
    return run_map(*cli);
  };
}

}  // namespace rescuemap::app
