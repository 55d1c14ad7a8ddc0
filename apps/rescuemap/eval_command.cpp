// rescuemap eval: trajectory errors against a reference (ATE/RPE), or a map
// quality figure without ground truth (--map-quality).

#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <map>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>
#include <fmt/core.h>
#include <nlohmann/json.hpp>

#include "command.hpp"
#include "rescuemap/core/error.hpp"
#include "rescuemap/eval/map_quality.hpp"
#include "rescuemap/eval/revisits.hpp"
#include "rescuemap/eval/trajectory_error.hpp"
#include "rescuemap/io/atomic_file.hpp"
#include "rescuemap/io/cloud_io.hpp"
#include "rescuemap/io/io_error.hpp"
#include "rescuemap/io/pose_io.hpp"
#include "rescuemap/io/scan_directory.hpp"
#include "rescuemap/io/top_view.hpp"
#include "rescuemap/io/trajectory_io.hpp"
#include "rescuemap/pipeline/sources.hpp"

namespace rescuemap::app {

namespace {

namespace fs = std::filesystem;
using nlohmann::json;

struct EvalOptions {
  std::string reference, estimate;
  std::string align = "none";
  std::string association = "timestamp";
  double max_dt = 0.02;
  int delta = 1;
  std::string report;
  bool per_pose = false;

  bool map_quality = false;
  std::string scans, trajectory, top_view;
  int start = -1, end = -1;
  double min_range = 0.0, max_range = 0.0;
  double radius = 0.3;
  int min_neighbors = 5;
  double noise_floor = 0.0;
  int sample_step = 1;
  std::string metric = "both";
  int threads = 1;

  // --revisits: pair consistency (revisits.hpp) of the scans under --trajectory.
  std::string revisits;            // pair list file ("i j [d]" per line, scan numbers) or "auto"
  std::vector<std::string> more_scans;  // --scans may be given several times: directories joined by scan number
  std::string pairs_from;          // reference trajectory to find the pairs in (with --revisits auto)
  int revisit_gap = 30;
  double revisit_radius = 4.0;
  int segment = 0;                 // > 0: per-segment drift against --pairs-from (or --reference)
  RevisitParams rv;
};

// A 3DTK directory's poses: scanNNN.frames (last line) where there is one, else
// scanNNN.pose; the scans themselves need not be there (reference_frames_2009
// holds frames only). Stamps are the scan numbers, start/end inclusive (-1 = open).
Trajectory trajectory_from_directory(const fs::path& dir, int start, int end) {
  std::map<int, fs::path> frames, pose;
  for (const auto& entry : fs::directory_iterator(dir)) {
    const std::string stem = entry.path().stem().string(), ext = entry.path().extension().string();
    if (stem.size() <= 4 || stem.rfind("scan", 0) != 0 || (ext != ".frames" && ext != ".pose")) continue;
    const std::string digits = stem.substr(4);
    if (digits.find_first_not_of("0123456789") != std::string::npos || digits.size() > 9) continue;
    const int number = std::stoi(digits);
    if ((start >= 0 && number < start) || (end >= 0 && number > end)) continue;
    (ext == ".frames" ? frames : pose)[number] = entry.path();
  }
  std::map<int, fs::path> all = pose;
  for (const auto& [n, p] : frames) all[n] = p;  // .frames wins over .pose
  Trajectory t;
  for (const auto& [number, path] : all) {
    if (path.extension() == ".frames") {
      const auto entries = read_frames(path);
      if (entries.empty()) throw ParseError(path.string(), ParseError::Where::kLine, 1, "no frames in the file");
      t.poses.push_back(entries.back().T_ours);
    } else {
      t.poses.push_back(read_pose(path));
    }
    t.stamps.push_back(static_cast<double>(number));
    t.names.push_back(path.stem().string());
  }
  if (t.poses.empty())
    throw ParseError(dir.string(), ParseError::Where::kNone, 0, "no scanNNN.frames or scanNNN.pose files");
  return t;
}

Trajectory load_trajectory(const fs::path& p) {
  if (fs::is_directory(p)) return trajectory_from_directory(p, -1, -1);
  if (!fs::exists(p)) throw ParseError(p.string(), ParseError::Where::kNone, 0, "no such file or directory");
  return read_trajectory(p);
}

json matrix_json(const Transform& T) {
  json m = json::array();
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c) m.push_back(T.matrix()(r, c));
  return m;
}

json number_or_null(double v) { return std::isfinite(v) ? json(v) : json(nullptr); }

int run_trajectory(const EvalOptions& o) {
  if (o.reference.empty() || o.estimate.empty())
    throw InvalidArgument("eval: --reference and --estimate are required (or use --map-quality)");
  TrajectoryErrorParams params;
  params.alignment = alignment_from_name(o.align);
  params.association = association_from_name(o.association);
  params.max_time_diff = o.max_dt;
  params.rpe_delta = o.delta;
  params.validate();

  const Trajectory ref = load_trajectory(o.reference);
  const Trajectory est = load_trajectory(o.estimate);
  const TrajectoryErrorResult r = trajectory_error(est.poses, est.stamps, ref.poses, ref.stamps, params);

  fmt::print("reference  {} ({} poses)\nestimate   {} ({} poses)\n", o.reference, ref.size(), o.estimate,
             est.size());
  fmt::print("associated {} pairs by {}, alignment {}\n\n", r.pairs.size(), association_name(params.association),
             alignment_name(params.alignment));
  fmt::print("{:<22}{:>12}{:>12}{:>12}{:>12}\n", "error", "rmse", "mean", "median", "max");
  auto row = [](const char* name, const ErrorStats& s) {
    fmt::print("{:<22}{:>12.4f}{:>12.4f}{:>12.4f}{:>12.4f}\n", name, s.rmse, s.mean, s.median, s.max);
  };
  row("ATE translation [m]", r.ate_trans);
  row("ATE rotation [deg]", r.ate_rot);
  row(fmt::format("RPE d={} trans [m]", o.delta).c_str(), r.rpe_trans);
  row(fmt::format("RPE d={} rot [deg]", o.delta).c_str(), r.rpe_rot);

  if (!o.report.empty()) {
    json j;
    j["mode"] = "trajectory";
    j["reference"] = o.reference;
    j["estimate"] = o.estimate;
    j["reference_poses"] = ref.size();
    j["estimate_poses"] = est.size();
    j["association"] = association_name(params.association);
    j["max_time_diff_s"] = params.max_time_diff;
    j["alignment"] = alignment_name(params.alignment);
    j["pairs"] = r.pairs.size();
    j["ate_rmse_m"] = r.ate_trans.rmse;
    j["ate_mean_m"] = r.ate_trans.mean;
    j["ate_median_m"] = r.ate_trans.median;
    j["ate_max_m"] = r.ate_trans.max;
    j["rot_rmse_deg"] = r.ate_rot.rmse;
    j["rot_max_deg"] = r.ate_rot.max;
    j["rpe_delta"] = params.rpe_delta;
    j["rpe_pairs"] = r.rpe_pairs;
    j["rpe_trans_rmse_m"] = r.rpe_trans.rmse;
    j["rpe_trans_max_m"] = r.rpe_trans.max;
    j["rpe_rot_rmse_deg"] = r.rpe_rot.rmse;
    j["rpe_rot_max_deg"] = r.rpe_rot.max;
    j["T_reference_estimate"] = matrix_json(r.T_reference_estimate);
    if (o.per_pose) {
      json per = json::array();
      for (std::size_t k = 0; k < r.pairs.size(); ++k) {
        const PosePair& p = r.pairs[k];
        per.push_back({{"estimate_index", p.estimate_index},
                       {"reference_index", p.reference_index},
                       {"stamp", est.stamps.size() > p.estimate_index ? est.stamps[p.estimate_index] : 0.0},
                       {"ate_m", r.ate_trans_per_pair[k]}});
      }
      j["per_pose"] = per;
    }
    write_file_atomic(o.report, j.dump(2) + "\n");
  }
  return kExitOk;
}

int run_map_quality(const EvalOptions& o) {
  if (o.scans.empty()) throw InvalidArgument("eval --map-quality: --scans DIR is required");
  MapQualityParams params;
  params.radius = o.radius;
  params.min_neighbors = o.min_neighbors;
  params.noise_floor = o.noise_floor;
  params.sample_step = o.sample_step;
  params.threads = o.threads;
  if (o.metric == "entropy") {
    params.plane_residual = false;
  } else if (o.metric == "plane") {
    params.entropy = false;
  } else if (o.metric != "both") {
    throw InvalidArgument("--metric '" + o.metric + "' is unknown (allowed: entropy, plane, both)");
  }
  params.validate();
  // The scans with the library's pose rule (pipeline/sources.hpp): the trajectory by scan number,
  // by order, or by line; without one, the directory's registered poses (.frames, else .pose).
  pipeline::SourceOptions so;
  so.start = o.start;
  so.end = o.end;
  so.pose_rule = pipeline::PoseRule::kRegistered;
  so.load.min_range = o.min_range;
  so.load.max_range = o.max_range;
  if (!o.trajectory.empty()) {
    so.poses = o.trajectory;
    so.trajectory = load_trajectory(o.trajectory);
  }
  std::unique_ptr<pipeline::ScanSource> source = pipeline::open_scan_source(o.scans, so);
  std::vector<PointCloud> clouds;
  std::vector<Transform> poses;
  std::vector<int> numbers;
  for (pipeline::SourceScan& s : pipeline::read_all(*source)) {
    clouds.push_back(std::move(s.input.cloud));
    poses.push_back(s.input.T_odom_scan);  // georeferenced input: both in the source's shifted frame
    numbers.push_back(s.number);
  }

  const MapQualityResult r = map_quality(std::span<const PointCloud>(clouds), poses, params);
  fmt::print("scans {} ({} points, {} evaluated), poses from {}\n", clouds.size(), r.map_points, r.queries,
             o.trajectory.empty() ? "the directory's .frames/.pose" : o.trajectory);
  fmt::print("neighbourhood radius {:.3f} m, at least {} points\n", params.radius, params.min_neighbors);
  if (params.entropy)
    fmt::print("mean map entropy        {:>10.4f}   ({} points, {} skipped; lower is better)\n",
               r.mean_map_entropy, r.entropy_points, r.entropy_skipped);
  if (params.plane_residual) {
    fmt::print("point-to-plane median   {:>10.4f} m ({} points, {} without other scans near)\n",
               r.plane_residual_median, r.plane_points, r.plane_skipped);
    fmt::print("mean of scan medians    {:>10.4f} m\n", r.plane_residual_mean_of_medians);
  }

  if (!o.top_view.empty()) {
    std::vector<Point3f> map;
    for (std::size_t i = 0; i < clouds.size(); ++i) {
      std::vector<Point3f> pts = clouds[i].points;
      transform_in_place(poses[i], pts);
      map.insert(map.end(), pts.begin(), pts.end());
    }
    write_top_view_png(o.top_view, map, poses, TopViewOptions{});
  }

  if (!o.report.empty()) {
    json j;
    j["mode"] = "map_quality";
    j["scans_dir"] = o.scans;
    j["trajectory"] = o.trajectory.empty() ? json("(directory poses)") : json(o.trajectory);
    j["scans"] = clouds.size();
    j["map_points"] = r.map_points;
    j["queries"] = r.queries;
    j["radius_m"] = params.radius;
    j["min_neighbors"] = params.min_neighbors;
    j["noise_floor_m"] = params.noise_floor;
    j["sample_step"] = params.sample_step;
    j["mean_map_entropy"] = number_or_null(r.mean_map_entropy);
    j["entropy_points"] = r.entropy_points;
    j["plane_residual_median_m"] = number_or_null(r.plane_residual_median);
    j["plane_residual_mean_of_medians_m"] = number_or_null(r.plane_residual_mean_of_medians);
    j["plane_points"] = r.plane_points;
    json per = json::array();
    for (std::size_t i = 0; i < clouds.size(); ++i) {
      json s = {{"number", numbers[i]}, {"points", clouds[i].size()}};
      if (params.plane_residual) {
        s["plane_median_m"] = number_or_null(r.scan_plane_median[i]);
        s["plane_points"] = r.scan_plane_points[i];
      }
      per.push_back(s);
    }
    j["per_scan"] = per;
    write_file_atomic(o.report, j.dump(2) + "\n");
  }
  return kExitOk;
}


// "i j [d]" per line (scan numbers), '#' comments and blank lines skipped.
std::vector<std::pair<int, int>> read_pair_list(const fs::path& path) {
  std::ifstream in(path);
  if (!in) throw ParseError(path.string(), ParseError::Where::kNone, 0, "cannot open the pair list");
  std::vector<std::pair<int, int>> pairs;
  std::string line;
  for (std::size_t no = 1; std::getline(in, line); ++no) {
    const auto hash = line.find('#');
    if (hash != std::string::npos) line.resize(hash);
    std::istringstream ls(line);
    long long i = 0, j = 0;
    if (!(ls >> i)) {
      std::string rest;
      if (std::istringstream(line) >> rest)
        throw ParseError(path.string(), ParseError::Where::kLine, no, "expected two scan numbers 'i j [d]'");
      continue;
    }
    if (!(ls >> j) || i < 0 || j < 0 || i > 1'000'000'000 || j > 1'000'000'000)
      throw ParseError(path.string(), ParseError::Where::kLine, no, "expected two scan numbers 'i j [d]' >= 0");
    pairs.emplace_back(static_cast<int>(i), static_cast<int>(j));
  }
  if (pairs.empty()) throw ParseError(path.string(), ParseError::Where::kNone, 0, "no pairs in the file");
  return pairs;
}

int run_revisits(const EvalOptions& o) {
  std::vector<std::string> dirs;
  if (!o.scans.empty()) dirs.push_back(o.scans);
  dirs.insert(dirs.end(), o.more_scans.begin(), o.more_scans.end());
  if (dirs.empty()) throw InvalidArgument("eval --revisits: --scans DIR is required (may be given several times)");
  if (o.trajectory.empty()) throw InvalidArgument("eval --revisits: --trajectory FILE (the poses to judge) is required");
  o.rv.validate();
  // Scans of every directory by number (each through the library's scan source: one load
  // rule for every front end); a number in two directories is an error.
  std::map<int, std::pair<std::string, PointCloud>> by_number;
  for (const std::string& d : dirs) {
    pipeline::SourceOptions so;
    so.start = o.start;
    so.end = o.end;
    so.ignore_poses = true;  // the poses judged are --trajectory's, by scan number
    // Those poses are in the files' frame, so the clouds stay there too (no run origin).
    so.load.shift_large_coordinates = false;
    auto source = pipeline::open_scan_source(d, so);
    for (pipeline::SourceScan& s : pipeline::read_all(*source)) {
      auto [it, fresh] = by_number.try_emplace(s.number, d, std::move(s.input.cloud));
      if (!fresh)
        throw InvalidArgument("eval --revisits: scan " + std::to_string(s.number) + " is in two directories (" +
                              it->second.first + ", " + d + ")");
    }
  }
  const Trajectory traj = load_trajectory(o.trajectory);
  auto pose_of = [](const Trajectory& t, int number, const std::string& what) -> const Transform& {
    for (std::size_t k = 0; k < t.size(); ++k)
      if (std::abs(t.stamps[k] - number) < 1e-6) return t.poses[k];
    throw InvalidArgument("eval --revisits: " + what + " has no pose stamped " + std::to_string(number) +
                          " (stamps must be the scan numbers)");
  };
  std::vector<std::pair<int, int>> pairs_numbers;
  Trajectory ref;
  const std::string ref_path = !o.pairs_from.empty() ? o.pairs_from : o.reference;
  if (!ref_path.empty()) ref = load_trajectory(ref_path);
  if (o.revisits == "auto") {
    if (ref_path.empty()) throw InvalidArgument("eval --revisits auto: --pairs-from REFERENCE is required");
    std::vector<Transform> rp;
    std::vector<int> rn;
    for (const auto& [n, path] : by_number) {
      rp.push_back(pose_of(ref, n, ref_path));
      rn.push_back(n);
    }
    for (const auto& [a, b] : revisit_pairs_from_trajectory(rp, o.revisit_gap, o.revisit_radius))
      pairs_numbers.emplace_back(rn[static_cast<std::size_t>(a)], rn[static_cast<std::size_t>(b)]);
  } else {
    pairs_numbers = read_pair_list(o.revisits);
  }
  // Load each scan once, in number order; index = position.
  std::map<int, int> index_of;
  std::vector<PointCloud> clouds;
  std::vector<Transform> poses;
  std::vector<int> numbers;
  for (auto& [n, dir_cloud] : by_number) {
    index_of[n] = static_cast<int>(clouds.size());
    clouds.push_back(std::move(dir_cloud.second));
    poses.push_back(pose_of(traj, n, o.trajectory));
    numbers.push_back(n);
  }
  std::vector<std::pair<int, int>> pairs;
  for (const auto& [a, b] : pairs_numbers) {
    if (!index_of.count(a) || !index_of.count(b))
      throw InvalidArgument("eval --revisits: pair (" + std::to_string(a) + ", " + std::to_string(b) +
                            ") names a scan that is not in --scans");
    pairs.emplace_back(index_of[a], index_of[b]);
  }
  const ConsistencyResult rev = pair_consistency(clouds, poses, pairs, o.rv);
  const ConsistencyResult seq = pair_consistency(clouds, poses, consecutive_pairs(clouds.size()), o.rv);
  fmt::print("scans {}, trajectory {}\n", clouds.size(), o.trajectory);
  fmt::print("{:<14}{:>7}{:>16}{:>12}{:>8}\n", "pairs", "count", "mean median [m]", "mean share", "broken");
  fmt::print("{:<14}{:>7}{:>16.4f}{:>12.3f}{:>8}\n", "revisits", rev.pairs.size(), rev.mean_median, rev.mean_share,
             rev.broken);
  fmt::print("{:<14}{:>7}{:>16.4f}{:>12.3f}{:>8}\n", "consecutive", seq.pairs.size(), seq.mean_median,
             seq.mean_share, seq.broken);
  std::vector<SegmentDrift> drift;
  if (o.segment > 0) {
    if (ref_path.empty()) throw InvalidArgument("eval --revisits --segment: --reference or --pairs-from is required");
    std::vector<Transform> rp;
    for (int n : numbers) rp.push_back(pose_of(ref, n, ref_path));
    drift = segment_drift(poses, rp, o.segment);
    fmt::print("\ndrift per {}-scan segment against {}\n{:>6}{:>6}{:>10}{:>10}{:>10}{:>8}\n", o.segment, ref_path,
               "from", "to", "path [m]", "err [m]", "err [deg]", "%");
    for (const SegmentDrift& s : drift)
      fmt::print("{:>6}{:>6}{:>10.2f}{:>10.3f}{:>10.2f}{:>8.2f}\n", numbers[static_cast<std::size_t>(s.from)],
                 numbers[static_cast<std::size_t>(s.to)], s.path_m, s.translation_m, s.rotation_deg, s.percent);
  }
  if (!o.report.empty()) {
    auto pairs_json = [&](const ConsistencyResult& r) {
      json a = json::array();
      for (const PairConsistency& p : r.pairs)
        a.push_back({{"i", numbers[static_cast<std::size_t>(p.i)]},
                     {"j", numbers[static_cast<std::size_t>(p.j)]},
                     {"median_m", number_or_null(p.median)},
                     {"share", p.share},
                     {"queries", p.queries},
                     {"broken", p.broken}});
      return a;
    };
    json j;
    j["mode"] = "revisits";
    j["trajectory"] = o.trajectory;
    j["scans"] = clouds.size();
    j["revisit_pairs"] = rev.pairs.size();
    j["revisit_mean_median_m"] = number_or_null(rev.mean_median);
    j["revisit_mean_share"] = rev.mean_share;
    j["revisit_broken"] = rev.broken;
    j["consecutive_mean_median_m"] = number_or_null(seq.mean_median);
    j["consecutive_mean_share"] = seq.mean_share;
    j["consecutive_broken"] = seq.broken;
    j["params"] = {{"min_range_m", o.rv.min_range}, {"max_range_m", o.rv.max_range},
                   {"sample_step", o.rv.sample_step}, {"max_dist_m", o.rv.max_dist},
                   {"good_dist_m", o.rv.good_dist},   {"broken_median_m", o.rv.broken_median},
                   {"broken_share", o.rv.broken_share}};
    j["revisits"] = pairs_json(rev);
    if (o.per_pose) j["consecutive"] = pairs_json(seq);
    json d = json::array();
    for (const SegmentDrift& s : drift)
      d.push_back({{"from", numbers[static_cast<std::size_t>(s.from)]},
                   {"to", numbers[static_cast<std::size_t>(s.to)]},
                   {"path_m", s.path_m},
                   {"translation_m", s.translation_m},
                   {"rotation_deg", s.rotation_deg},
                   {"percent", s.percent}});
    if (!drift.empty()) j["segment_drift"] = d;
    write_file_atomic(o.report, j.dump(2) + "\n");
  }
  return kExitOk;
}

}  // namespace

Action add_eval_command(CLI::App& app) {
  auto o = std::make_shared<EvalOptions>();
  app.footer(
      "Trajectory mode: ATE after optional alignment and RPE (Sturm et al. 2012), as a table and JSON.\n"
      "  Trajectories: TUM, KITTI poses, Stanford bun.conf, or a 3DTK scan directory (last .frames line,\n"
      "  else .pose; stamps = scan numbers). Report keys: ate_rmse_m ate_max_m rot_rmse_deg\n"
      "  rpe_trans_rmse_m rpe_rot_rmse_deg (and more).\n"
      "Map-quality mode (--map-quality --scans DIR [--trajectory FILE]): mean map entropy and the\n"
      "  point-to-plane residual of each scan against the others; lower is better. Without --trajectory\n"
      "  the directory's own .frames/.pose are used.\n"
      "Revisit mode (--revisits FILE|auto --scans DIR [--also-scans DIR2] --trajectory T): per pair the median NN\n"
      "  distance (m, under --pair-max-dist) from scan j to scan i and the share within --pair-good-dist; mean\n"
      "  over pairs and the broken count (median > 0.3 m or share < 20 %), for the pairs and for consecutive\n"
      "  scans; --segment N adds the drift per N-scan segment against the reference.\n"
      "Exit codes: 0 ok, 2 bad input or usage.");
  app.add_option("--reference", o->reference, "Reference trajectory: TUM, KITTI, bun.conf file or 3DTK directory");
  app.add_option("--estimate", o->estimate, "Estimated trajectory, same formats as --reference");
  app.add_option("--align", o->align, "Alignment of the estimate before ATE: none | se3 (Umeyama, positions)")
      ->capture_default_str();
  app.add_option("--association", o->association,
                 "Pairing of poses: timestamp (closest stamp within --max-dt, one-to-one) | index")
      ->capture_default_str();
  app.add_option("--max-dt", o->max_dt, "Largest stamp difference for timestamp association, seconds [0, 1e6]")
      ->capture_default_str();
  app.add_option("--delta", o->delta, "RPE step: pairs (i, i + delta) of associated poses, [1, 1e6]")
      ->capture_default_str();
  app.add_option("--report", o->report, "Write the figures as JSON to this file (temp file + rename)");
  app.add_flag("--per-pose", o->per_pose, "Trajectory mode: add each pair's ATE (m) to the JSON report");

  app.add_flag("--map-quality", o->map_quality, "Map-quality mode instead of trajectory errors");
  app.add_option("--scans", o->scans, "Map-quality mode: scan directory (3DTK scanNNN.3d/.asc or numbered files)");
  app.add_option("--trajectory", o->trajectory,
                 "Map-quality mode: poses T_map_scan (TUM/KITTI; stamps = scan numbers, or one pose per scan in "
                 "order); default: the directory's .frames/.pose");
  app.add_option("--start", o->start, "Map-quality mode: first scan number (-1 = first)")->capture_default_str();
  app.add_option("--end", o->end, "Map-quality mode: last scan number, inclusive (-1 = last)")->capture_default_str();
  app.add_option("--min-range", o->min_range, "Map-quality mode: drop points closer than this, m (0 = keep)")
      ->capture_default_str();
  app.add_option("--max-range", o->max_range, "Map-quality mode: drop points farther than this, m (0 = keep)")
      ->capture_default_str();
  app.add_option("--radius", o->radius, "Map-quality mode: neighbourhood radius, m (0, 100]")->capture_default_str();
  app.add_option("--min-neighbors", o->min_neighbors, "Map-quality mode: smallest neighbourhood used, [3, 1e6]")
      ->capture_default_str();
  app.add_option("--noise-floor", o->noise_floor,
                 "Map-quality mode: sigma added to each covariance axis for the entropy, m [0, 1] (0 = plain MME)")
      ->capture_default_str();
  app.add_option("--sample-step", o->sample_step, "Map-quality mode: evaluate every k-th map point, [1, 1e6]")
      ->capture_default_str();
  app.add_option("--metric", o->metric, "Map-quality mode: entropy | plane | both")->capture_default_str();
  app.add_option("--threads", o->threads, "Map-quality mode: worker threads, [1, 1024]")->capture_default_str();
  app.add_option("--top-view", o->top_view, "Map-quality mode: also write a top-view PNG of the map and poses");

  app.add_option("--revisits", o->revisits,
                 "Revisit mode: pair list FILE ('i j [d]' per line, scan numbers) or 'auto' (found in --pairs-from); "
                 "judges --trajectory on the pairs and on consecutive scans");
  app.add_option("--also-scans", o->more_scans, "Revisit mode: more scan directories, joined by scan number");
  app.add_option("--pairs-from", o->pairs_from, "Revisit mode: reference trajectory for --revisits auto / --segment");
  app.add_option("--revisit-gap", o->revisit_gap, "Revisit mode, auto: j - i at least, scans [1, 1e9]")
      ->capture_default_str();
  app.add_option("--revisit-radius", o->revisit_radius, "Revisit mode, auto: reference positions within, m")
      ->capture_default_str();
  app.add_option("--segment", o->segment, "Revisit mode: drift per segment of N scans against the reference (0 = off)")
      ->capture_default_str();
  app.add_option("--pair-min-range", o->rv.min_range, "Revisit mode: scan-frame range filter, m")->capture_default_str();
  app.add_option("--pair-max-range", o->rv.max_range, "Revisit mode: scan-frame range filter, m")->capture_default_str();
  app.add_option("--pair-sample-step", o->rv.sample_step, "Revisit mode: every k-th point of scan j is a query")
      ->capture_default_str();
  app.add_option("--pair-max-dist", o->rv.max_dist, "Revisit mode: NN distances beyond are left out of the median, m")
      ->capture_default_str();
  app.add_option("--pair-good-dist", o->rv.good_dist, "Revisit mode: a query within this counts for the share, m")
      ->capture_default_str();

  return [o]() {
    o->rv.threads = o->threads;
    if (!o->revisits.empty()) return run_revisits(*o);
    return o->map_quality ? run_map_quality(*o) : run_trajectory(*o);
  };
}

}  // namespace rescuemap::app
