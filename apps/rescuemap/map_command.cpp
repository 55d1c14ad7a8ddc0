// `rescuemap map INPUT`: maps a sequence of 3D scans (SYSTEM.md §5-7, issue 5).
//
// Input: a 3DTK/uos directory (scanNNN.3d/.asc with .pose or .frames), a
// directory of numbered PLY/PCD/KITTI .bin files with a TUM/KITTI trajectory
// (--poses) or without poses (identity), a directory named by a Stanford
// bun.conf (--poses bun.conf: its order and file names), or a dump written by
// --dump (playback: same parameters and threads give bit-identical poses).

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

namespace rescuemap::app {

namespace {

namespace fs = std::filesystem;
using json = nlohmann::json;

// A scan sequence, read lazily (one scan in memory at a time before the mapper).
struct InputSequence {
  std::string kind;                      // "3dtk", "clouds", "bun.conf", "dump"
  std::vector<std::string> names;        // one per scan, for .frames files and reports
  std::function<ScanInput(std::size_t)> get;
  std::optional<DumpContents> dump;      // playback: the recorded run
  json bag;                              // ROS bag input: topics, frames, pose source (report)
  std::size_t size() const { return names.size(); }
};

std::string scan_name(int number) { return fmt::format("scan{:03d}", number); }

ReadOptions read_options(const MapInputParams& in, const InputFormatFlags& format) {
  ReadOptions o;
  o.min_range = in.min_range;
  o.max_range = in.max_range;
  o.drop_non_finite = true;
  // A point at 1e30 from a broken driver would stop the mapper's index mid-run: dropped and
  // counted here, with the file named (docs/io.md).
  o.max_abs_coordinate = kDefaultCoordinateBound;
  format.apply(o);
  o.validate();
  return o;
}

// One scan's cloud, with the reader's warnings and what the coordinate bound dropped on stderr.
PointCloud load_scan_cloud(const fs::path& file, const ReadOptions& ro) {
  ReadStats st;
  PointCloud c = read_cloud(file, ro, &st);
  print_read_warnings(st);
  if (st.dropped_out_of_bound > 0)
    fmt::print(stderr, "warning: {}: {} of {} points beyond |coordinate| {} m (or non-finite) dropped\n",
               file.string(), st.dropped_out_of_bound, st.read, ro.max_abs_coordinate);
  return c;
}

// Poses from a trajectory file for a directory of clouds: by name (bun.conf),
// else by integer stamp equal to the scan number, else by scan number as line index.
std::optional<Transform> pose_from_trajectory(const Trajectory& traj, const ScanEntry& e, double* stamp) {
  const std::string stem = e.cloud.stem().string();
  if (!traj.names.empty()) {
    for (std::size_t k = 0; k < traj.size(); ++k)
      if (fs::path(traj.names[k]).stem().string() == stem) return traj.poses[k];
    return std::nullopt;
  }
  for (std::size_t k = 0; k < traj.size(); ++k)
    if (traj.stamps[k] == static_cast<double>(e.number)) {
      *stamp = traj.stamps[k];
      return traj.poses[k];
    }
  if (e.number >= 0 && static_cast<std::size_t>(e.number) < traj.size()) {
    *stamp = traj.stamps[static_cast<std::size_t>(e.number)];
    return traj.poses[static_cast<std::size_t>(e.number)];
  }
  return std::nullopt;
}

InputSequence open_input(const fs::path& input, int start, int end, const std::string& poses_file,
                         bool ignore_poses, const MapInputParams& in, const InputFormatFlags& format) {
  InputSequence seq;
  if (is_dump(input)) {
    seq.kind = "dump";
    seq.dump = read_dump(input);
    for (std::size_t k = 0; k < seq.dump->scans.size(); ++k) {
      const DumpScan& s = seq.dump->scans[k];
      if ((start >= 0 && s.index < start) || (end >= 0 && s.index > end)) continue;
      seq.names.push_back(scan_name(s.index));
    }
    const DumpContents* d = &*seq.dump;
    const int first = start;
    const int last = end;
    seq.get = [d, first, last](std::size_t k) {
      std::size_t seen = 0;
      for (const DumpScan& s : d->scans) {
        if ((first >= 0 && s.index < first) || (last >= 0 && s.index > last)) continue;
        if (seen++ == k) return ScanInput{s.cloud, s.T_odom_scan, s.stamp};
      }
      throw InvalidArgument("dump scan out of range");
    };
    return seq;
  }
  // Raw 2D logs (the simulator's nodding-scanner logs, include/rescuemap/io/raw_log.hpp):
  // each stop's 2D scans and tilt readings are assembled into its 3D scan here.
  if (!fs::is_directory(input) && is_raw_log(input)) {
    seq.kind = "raw-log";
    auto stops = std::make_shared<std::vector<RawStop>>();
    for (RawStop& s : read_raw_log(input))
      if (!((start >= 0 && s.index < start) || (end >= 0 && s.index > end))) stops->push_back(std::move(s));
    for (const RawStop& s : *stops) seq.names.push_back(scan_name(s.index));
    seq.get = [stops](std::size_t k) {
      const RawStop& s = stops->at(k);
      return ScanInput{assemble_stop(s).cloud, T_odom_robot(s), s.stamp};
    };
    return seq;
  }

  if (!fs::is_directory(input))
    throw ParseError(input.string(), ParseError::Where::kNone, 0,
                     "not a scan directory or a dump (expected scanNNN.3d/.asc/.ply/.pcd/.bin files or dump.rmd)");
  const ReadOptions ro = read_options(in, format);
  std::optional<Trajectory> traj;
  if (!poses_file.empty()) traj = read_trajectory(poses_file);

  if (traj && !traj->names.empty()) {
    // bun.conf: the sequence is the file's order; clouds found by name beside it.
    seq.kind = "bun.conf";
    std::vector<fs::path> files;
    std::vector<Transform> poses;
    for (std::size_t k = 0; k < traj->size(); ++k) {
      if ((start >= 0 && static_cast<int>(k) < start) || (end >= 0 && static_cast<int>(k) > end)) continue;
      fs::path f = input / traj->names[k];
      if (f.extension().empty()) f += ".ply";  // bun.conf names with or without the extension
      if (!fs::exists(f))
        throw ParseError(poses_file, ParseError::Where::kNone, 0, "names a scan that is not in " + input.string() + ": " + f.filename().string());
      files.push_back(f);
      poses.push_back(ignore_poses ? Transform::Identity() : traj->poses[k]);
      seq.names.push_back(fs::path(traj->names[k]).stem().string());
    }
    seq.get = [files, poses, ro](std::size_t k) {
      return ScanInput{load_scan_cloud(files[k], ro), poses[k], static_cast<double>(k)};
    };
    return seq;
  }

  const std::vector<ScanEntry> entries = list_scan_directory(input, start, end);
  seq.kind = traj ? "clouds+trajectory" : "3dtk";
  std::vector<Transform> poses;
  std::vector<double> stamps;
  for (const ScanEntry& e : entries) {
    double stamp = e.number;
    Transform T = Transform::Identity();
    if (ignore_poses) {
    } else if (traj) {
      auto p = pose_from_trajectory(*traj, e, &stamp);
      if (!p)
        throw ParseError(poses_file, ParseError::Where::kNone, 0,
                         "has no pose for scan " + std::to_string(e.number) + " (" + e.cloud.filename().string() + ")");
      T = *p;
    } else if (!e.pose.empty()) {
      T = read_pose(e.pose);
    } else if (!e.frames.empty()) {
      T = read_pose(e.frames);  // the last line of the .frames file
    }
    poses.push_back(T);
    stamps.push_back(stamp);
    seq.names.push_back(scan_name(e.number));
  }
  seq.get = [entries, poses, stamps, ro](std::size_t k) {
    return ScanInput{load_scan_cloud(entries[k].cloud, ro), poses[k], stamps[k]};
  };
  return seq;
}

// A ROS bag (bag_input.hpp): its scans decoded up front (one pass for poses and
// tf, one for the scans), with the bag's stamps; --start/--end select by scan index.
InputSequence open_bag_input(const fs::path& input, int start, int end, const BagCli& bag_cli, const MapInputParams& in) {
  auto bag = open_bag(input);
  auto set = std::make_shared<BagScanSet>(read_bag_scans(*bag, bag_cli.params()));
  InputSequence seq;
  seq.kind = "bag-" + set->kind;
  seq.bag = bag_scan_set_json(*set);
  std::vector<std::size_t> keep;
  for (std::size_t k = 0; k < set->scans.size(); ++k)
    if (!((start >= 0 && static_cast<int>(k) < start) || (end >= 0 && static_cast<int>(k) > end))) {
      keep.push_back(k);
      seq.names.push_back(scan_name(static_cast<int>(k)));
    }
  const double lo = in.min_range, hi = in.max_range;
  seq.get = [set, keep, lo, hi](std::size_t i) {
    BagScan& s = set->scans.at(keep.at(i));
    ScanInput out{std::move(s.cloud), s.T_odom_scan, s.stamp};
    if (lo > 0.0 || hi > 0.0) {
      std::vector<bool> k(out.cloud.size());
      for (std::size_t j = 0; j < k.size(); ++j) {
        const float r = out.cloud.points[j].norm();
        k[j] = r >= lo && (hi <= 0.0 || r <= hi);
      }
      out.cloud.filter(k);
    }
    return out;
  };
  return seq;
}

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
  std::string strategy;
  int threads = 1;
  int start = -1, end = -1;
  BagCli bag;
  std::string poses;
  bool no_poses = false;
  std::vector<double> filter_range;
  double voxel = 0.0;
  double sparse = 0.0;
  double max_dist = 0.0, shrink = 1.0, icp_min_dist = 0.0, epsilon = 0.0, min_inlier = 0.0;
  int max_iter = 0;
  std::string minimizer;
  bool relax = false;
  std::string metascan_backend;
  double link_dist = 0.0;
  bool loop = true;
  std::vector<double> max_jump;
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
  if (cli.given("--strategy")) m.strategy = strategy_from_name(cli.strategy);
  if (cli.given("--threads")) m.threads = cli.threads;
  if (cli.given("--voxel")) m.voxel.size = cli.voxel;
  if (cli.given("--sparse")) {
    m.sparse_map.enabled = cli.sparse > 0.0;
    if (cli.sparse > 0.0) m.sparse_map.min_dist = cli.sparse;
  }
  if (cli.given("--max-dist")) m.icp.max_dist = cli.max_dist;
  if (cli.given("--shrink")) m.icp.shrink = cli.shrink;
  if (cli.given("--min-dist")) m.icp.min_dist = cli.icp_min_dist;
  if (cli.given("--max-iter")) m.icp.max_iterations = cli.max_iter;
  if (cli.given("--epsilon")) m.icp.epsilon = cli.epsilon;
  if (cli.given("--minimizer")) m.icp.minimizer = minimizer_from_name(cli.minimizer);
  if (cli.given("--min-inlier-ratio")) m.rejection.min_inlier_ratio = cli.min_inlier;
  if (cli.given("--relax")) m.relax.enabled = cli.relax;
  if (cli.given("--metascan-backend")) m.metascan_backend = cli.metascan_backend;
  if (cli.given("--link-dist")) m.relax.link_dist = cli.link_dist;
  if (cli.given("--loop")) m.loop.enabled = cli.loop;
  if (cli.given("--max-jump")) {
    m.rejection.max_jump_translation = cli.max_jump.at(0);
    m.rejection.max_jump_rotation_deg = cli.max_jump.at(1);
  }
  if (cli.given("--filter-range")) {
    c.input.min_range = cli.filter_range.at(0);
    c.input.max_range = cli.filter_range.at(1);
  }
  c.validate();
  return c;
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

  InputSequence seq = is_bag_path(cli.input)
                          ? open_bag_input(cli.input, cli.start, cli.end, cli.bag, config.input)
                          : open_input(cli.input, cli.start, cli.end, cli.poses, cli.no_poses, config.input, cli.format);
  if (seq.size() == 0) throw ParseError(cli.input, ParseError::Where::kNone, 0, "no scans in the selected range");
  std::optional<DumpWriter> dump;
  if (!cli.dump.empty()) dump.emplace(cli.dump, config_yaml);

  Mapper mapper(config.mapper);
  const bool show_progress = cli.progress || (!cli.quiet && ::isatty(::fileno(stderr)));
  std::uint64_t version = 0;
  for (std::size_t k = 0; k < seq.size(); ++k) {
    ScanInput scan = seq.get(k);
    if (dump) dump->write_scan(DumpScan{static_cast<int>(k), scan.stamp, scan.T_odom_scan, scan.cloud});
    // The mapper names neither file nor scan in its errors; the sequence does.
    const ScanReport& r = [&]() -> const ScanReport& {
      try {
        return mapper.add_scan(std::move(scan));
      } catch (const InvalidArgument& e) {
        throw InvalidArgument(cli.input + ": scan " + std::to_string(k) + " (" + seq.names[k] + "): " + e.what());
      }
    }();
    if (dump) {
      DumpPoses p{mapper.pose_version(), {{r.index, mapper.pose(r.index)}}};
      if (mapper.pose_version() != version)
        for (int i = 0; i < r.index; ++i) p.poses.emplace_back(i, mapper.pose(i));
      dump->write_poses(p);
    }
    version = mapper.pose_version();
    if (show_progress) {
      const double elapsed = std::chrono::duration<double>(std::chrono::steady_clock::now() - t_start).count();
      const double per = elapsed / static_cast<double>(k + 1);
      std::fprintf(stderr, "\rscan %zu of %zu  %zu points  %.0f ms  ETA %.1f s  %s   ", k + 1, seq.size(), r.points,
                   r.time_ms, per * static_cast<double>(seq.size() - k - 1), r.accepted ? "" : "rejected");
      std::fflush(stderr);
    }
  }
  mapper.finish();
  if (show_progress) std::fputc('\n', stderr);
  const int n = static_cast<int>(mapper.num_scans());
  if (dump) {
    DumpPoses p{mapper.pose_version(), {}};
    for (int i = 0; i < n; ++i) p.poses.emplace_back(i, mapper.pose(i));
    dump->write_poses(p);
    dump->close();
  }
  const double total_ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t_start).count();

  // Playback: compare with the poses the recorded run ended with.
  json playback;
  if (seq.dump && !seq.dump->pose_updates.empty() && cli.start < 0 && cli.end < 0) {
    std::vector<std::optional<Transform>> recorded(static_cast<std::size_t>(n));
    for (const DumpPoses& u : seq.dump->pose_updates)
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
                {"recorded_complete", seq.dump->complete}};
    if (!cli.quiet)
      std::fprintf(stderr, "playback: %d of %d poses bit-identical to the recorded run (max difference %.3g)%s\n",
                   identical, compared, max_diff, seq.dump->complete ? "" : "; the dump was cut short");
  }

  Trajectory traj;
  std::vector<Transform> poses;
  std::vector<bool> rejected;
  int n_rejected = 0;
  for (int i = 0; i < n; ++i) {
    const ScanReport& r = mapper.reports()[static_cast<std::size_t>(i)];
    traj.stamps.push_back(mapper.stamp(i));
    traj.poses.push_back(mapper.pose(i));
    poses.push_back(mapper.pose(i));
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
      write_frames(fs::path(cli.out_dir) / (seq.names[static_cast<std::size_t>(i)] + ".frames"),
                   {FramesEntry{mapper.odometry(i), type}, FramesEntry{mapper.pose(i), type}});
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
    if (!cli.map.empty()) write_cloud(cli.map, merged);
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
  rep["input_kind"] = seq.kind;
  if (!seq.bag.is_null()) rep["bag"] = seq.bag;
  rep["threads"] = config.mapper.threads;
  rep["total_time_ms"] = total_ms;
  rep["mapping_time_ms"] = 0.0;
  double mapping_ms = 0.0;
  rep["scans"] = json::array();
  for (int i = 0; i < n; ++i) {
    const ScanReport& r = mapper.reports()[static_cast<std::size_t>(i)];
    mapping_ms += r.time_ms;
    rep["scans"].push_back({{"index", r.index},
                            {"name", seq.names[static_cast<std::size_t>(i)]},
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
                            {"loop_edges", r.loop_edges},
                            {"loop_closed", r.loop_closed},
                            {"start", r.start},
                            {"points", r.points},
                            {"reduced_points", r.reduced_points},
                            {"voxel_size", r.voxel_size},
                            {"max_dist", r.max_dist},
                            {"stamp", r.stamp},
                            {"T_map_scan", pose_json(mapper.pose(i))}});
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
    const Transform T_a_b = mapper.pose(a).inverse() * mapper.pose(b);
    const Transform O_a_b = mapper.odometry(a).inverse() * mapper.odometry(b);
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
                         csv_field(seq.names[static_cast<std::size_t>(i)]), r.accepted ? 1 : 0, csv_field(r.reason),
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
  // Defaults in the help come from the parameter structs, so they cannot drift.
  const MapConfig d;
  const MapperParams& dm = d.mapper;
  const TopViewOptions dtv;
  auto& o = c.opt;
  o["--strategy"] = sub.add_option("--strategy", c.strategy,
                                   fmt::format("odometry | pairwise | pairwise-iterated | metascan (default {})",
                                               strategy_name(dm.strategy)));
  o["--threads"] = sub.add_option("--threads", c.threads, fmt::format("worker threads, [1, 256] (default {}); poses "
                                                                      "do not depend on it",
                                                                      dm.threads));
  sub.add_option("--start", c.start, "first scan number (inclusive, like 3DTK -s; default: first)");
  sub.add_option("--end", c.end, "last scan number (inclusive, like 3DTK -e; default: last)");
  sub.add_option("--poses", c.poses,
                 "trajectory with the initial poses (TUM, KITTI, or a Stanford bun.conf, whose order and names "
                 "then define the sequence); default: the .pose/.frames files, else identity");
  sub.add_flag("--no-poses", c.no_poses, "ignore every initial pose (all identity)");
  o["--filter-range"] = sub.add_option("--filter-range", c.filter_range,
                                       fmt::format("MIN MAX: keep points with MIN <= range <= MAX (m); 0 = no "
                                                   "bound (default {} {}; 3dtk_dat wants 0.48 30)",
                                                   d.input.min_range, d.input.max_range))
                            ->expected(2);
  o["--voxel"] = sub.add_option("--voxel", c.voxel, fmt::format("voxel edge (m) for reducing scans before "
                                                                "matching; 0 = derived from the first scan's range (adaptive.voxel, "
                                                                "false = off) (default {})",
                                                                dm.voxel.size));
  o["--sparse"] = sub.add_option("--sparse", c.sparse,
                                 fmt::format("sparse point map d_min (m) for the metascan; 0 = keep every point "
                                             "(default {})",
                                             dm.sparse_map.enabled ? dm.sparse_map.min_dist : 0.0));
  o["--max-dist"] = sub.add_option("--max-dist", c.max_dist, fmt::format("ICP correspondence distance of the first "
                                                                         "iteration (m); 0 = adaptive, from the odometry's "
                                                                         "residual (default {})",
                                                                         dm.icp.max_dist));
  o["--shrink"] = sub.add_option("--shrink", c.shrink, fmt::format("factor per ICP iteration on the distance, (0, "
                                                                   "1]; 1 = fixed (default {})",
                                                                   dm.icp.shrink));
  o["--min-dist"] = sub.add_option("--min-dist", c.icp_min_dist, fmt::format("lower bound of the shrinking ICP distance "
                                                                             "(m, default {})",
                                                                             dm.icp.min_dist));
  o["--max-iter"] = sub.add_option("--max-iter", c.max_iter, fmt::format("ICP iterations at most (default {})", dm.icp.max_iterations));
  o["--epsilon"] = sub.add_option("--epsilon", c.epsilon, fmt::format("ICP stops when |dMSE| < epsilon (m^2, default {})", dm.icp.epsilon));
  o["--minimizer"] = sub.add_option("--minimizer", c.minimizer, fmt::format("svd | ortho | quat | dualquat | plane | gicp (default {})", minimizer_name(dm.icp.minimizer)));
  o["--min-inlier-ratio"] = sub.add_option("--min-inlier-ratio", c.min_inlier,
                                           fmt::format("reject a scan whose correspondence share is below, [0, 1] "
                                                       "(default {})",
                                                       dm.rejection.min_inlier_ratio));
  o["--metascan-backend"] = sub.add_option("--metascan-backend", c.metascan_backend,
                                           fmt::format("index of the metascan: incremental (grows per scan) or a "
                                                       "search backend rebuilt over it per scan: kdtree, "
                                                       "nanoflann, ... (default {})",
                                                       dm.metascan_backend));
  o["--relax"] = sub.add_flag("--relax,!--no-relax", c.relax,
                              "global relaxation at the end (LUM-style: links between overlapping scans, registered "
                              "anew each round, pose-graph LM on SE(3), first scan fixed; default " +
                                  std::string(dm.relax.enabled ? "on" : "off") + ")");
  o["--link-dist"] = sub.add_option("--link-dist", c.link_dist,
                                    "M: the relaxation links scans whose scanner positions are within M metres; 0 = "
                                    "only the graph's own edges (default " + fmt::format("{}", dm.relax.link_dist) +
                                        ")");
  o["--loop"] = sub.add_flag("--loop,!--no-loop", c.loop,
                             "online loop closing while mapping (metascan, pairwise): candidates by position within "
                             "a radius that grows with the drift, and by Scan Context; verified, checked for "
                             "consistency, then the error is distributed and the graph relaxed (default " +
                                 std::string(dm.loop.enabled ? "on" : "off") + ")");
  o["--max-jump"] = sub.add_option("--max-jump", c.max_jump,
                                   fmt::format("M DEG: reject a scan whose odometry step exceeds M metres or DEG "
                                               "degrees (default {} {})",
                                               dm.rejection.max_jump_translation,
                                               dm.rejection.max_jump_rotation_deg))
                        ->expected(2);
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
  return [cli] { return run_map(*cli); };
}

}  // namespace rescuemap::app
