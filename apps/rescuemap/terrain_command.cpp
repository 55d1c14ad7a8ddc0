// `rescuemap terrain MAP_OR_RUN --robot profiles/robot-X.yaml --out DIR`: what
// the 3D map answers for a robot (issue 17, docs/terrain.md): a 2.5D elevation
// grid, its traversability for the robot, and an OctoMap of the occupancy.
//
// MAP_OR_RUN is a map cloud file (PLY/PCD/XYZ/3DTK; no sensor origins, so the
// OctoMap has no free space), a scan directory with its poses (.pose/.frames,
// or --poses TUM/KITTI with the mapped trajectory), or a dump of a mapping run
// (`rescuemap map --dump`: the poses the run ended with). Scans are inserted
// one by one with their sensor origins, as a live robot would.

#include <algorithm>
#include <chrono>
#include <filesystem>
#include <fstream>
#include <functional>
#include <memory>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>
#include <fmt/core.h>
#include <nlohmann/json.hpp>

#include "command.hpp"
#include "config_flags.hpp"
#include "robot_profile_yaml.hpp"
#include "terrain_outputs.hpp"
#include "rescuemap/config/yaml.hpp"
#include "rescuemap/core/error.hpp"
#include "rescuemap/core/transform.hpp"
#include "rescuemap/io/cloud_io.hpp"
#include "rescuemap/io/dump.hpp"
#include "rescuemap/io/input_file.hpp"
#include "rescuemap/io/io_error.hpp"
#include "rescuemap/io/pose_io.hpp"
#include "rescuemap/pipeline/sources.hpp"
#include "rescuemap/io/trajectory_io.hpp"
#include "rescuemap/terrain/dynamic_points.hpp"
#include "rescuemap/terrain/elevation_map.hpp"
#include "rescuemap/terrain/occupancy_export.hpp"
#include "rescuemap/terrain/stand_footprint.hpp"
#include "rescuemap/terrain/terrain_schema.hpp"
#include "rescuemap/terrain/traversability.hpp"

namespace rescuemap::app {

namespace terrain_cli {  // named, not anonymous: the CLI is a unity build

namespace fs = std::filesystem;
using json = nlohmann::json;

// The files and the scans' loading; everything else is a TerrainParams key
// (terrain_schema.hpp), bound to its flag through the schema.
struct TerrainCli {
  std::string input, profile, robot, out, poses;
  bool print_config = false;
  double min_range = 0.0, max_range = 0.0;
  std::vector<double> sensor_in_scan = {0.0, 0.0, 0.0};
  ConfigFlags<TerrainParams> flags{terrain_schema(), TerrainParams{}};
};

// One scan in the map frame with its sensor origin, or the whole map (no origin).
struct Piece {
  PointCloud points;  // map frame
  std::optional<Eigen::Vector3d> origin;
  std::optional<Transform> T_map_scan;  // the scan's pose (scans and dumps)
};

struct Input {
  std::string kind;
  std::size_t pieces = 0;
  std::function<Piece(std::size_t)> get;
};

Input open_terrain_input(const TerrainCli& cli) {
  const fs::path in = cli.input;
  const Eigen::Vector3d sensor(cli.sensor_in_scan[0], cli.sensor_in_scan[1], cli.sensor_in_scan[2]);
  Input input;
  if (is_dump(in)) {
    auto dump = std::make_shared<DumpContents>(read_dump(in));
    // The last pose each scan got (the run's final poses; odometry where none was recorded).
    auto poses = std::make_shared<std::map<int, Transform>>();
    for (const DumpPoses& u : dump->pose_updates)
      for (const auto& [index, T] : u.poses) (*poses)[index] = T;
    input.kind = "dump";
    input.pieces = dump->scans.size();
    input.get = [dump, poses, sensor](std::size_t k) {
      const DumpScan& s = dump->scans[k];
      auto it = poses->find(s.index);
      const Transform T = it != poses->end() ? it->second : s.T_odom_scan;
      return Piece{transformed(s.cloud, T), T * sensor, T};
    };
    return input;
  }
  if (fs::is_directory(in)) {
    // The library's scan source and pose rule (pipeline/sources.hpp): --poses by scan number,
    // order or line, else the registered poses beside the scans (.frames, then .pose).
    pipeline::SourceOptions so;
    so.poses = cli.poses;
    so.pose_rule = pipeline::PoseRule::kRegistered;
    so.require_poses = true;
    so.load.min_range = cli.min_range;
    so.load.max_range = cli.max_range;
    so.load.shift_large_coordinates = false;  // the grids are written in the map's own frame
    auto source = std::shared_ptr<pipeline::ScanSource>(pipeline::open_scan_source(in, so));
    input.kind = cli.poses.empty() ? "scans" : "scans+trajectory";
    input.pieces = source->size();
    // Pieces are taken in order, once each (the terrain loop below).
    input.get = [source, sensor](std::size_t) {
      std::optional<pipeline::SourceScan> s = source->next();
      if (!s) throw InvalidArgument("terrain: the scan source ended early");
      const Transform T = s->input.T_odom_scan;
      return Piece{transformed(s->input.cloud, T), T * sensor, T};
    };
    return input;
  }
  if (!fs::exists(in)) throw ParseError(in.string(), ParseError::Where::kNone, 0, "no such file or directory");
  input.kind = "map";
  input.pieces = 1;
  input.get = [in](std::size_t) {
    ReadOptions map_ro;
    map_ro.drop_non_finite = true;
    return Piece{read_cloud(in, map_ro), std::nullopt, std::nullopt};
  };
  return input;
}

// Below this share of returns from above, the sensor origin is taken to be wrong (warned).
// The simulated arena reads 46 %, 3dtk_dat 37 %, hannover1 61 % with the scanner 1.1 m up and
// 4.7 % with the origin of its scan frame, which lies on the ground.
constexpr double kMinFromAboveShare = 0.15;

double median(std::vector<double> v) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}

int run_terrain(const TerrainCli& cli) {
  // Precedence: the defaults < --profile FILE < --robot FILE (robot.*) < the flags < --set KEY=VALUE.
  TerrainParams params;
  if (!cli.profile.empty()) config::read_yaml_text(terrain_schema(), read_input_file(cli.profile), params, cli.profile);
  if (!cli.robot.empty()) params.traversability.robot = load_robot_profile(cli.robot);
  cli.flags.apply(params);
  params.validate();
  if (cli.print_config) {
    std::fputs(config::to_yaml(terrain_schema(), params,
                               "# rescuemap terrain profile (rescuemap terrain --profile FILE): the effective settings.\n"
                               "# Every key is optional; docs/config.md (\"Terrain\") is the table.\n\n")
                   .c_str(),
               stdout);
    return kExitOk;
  }
  if (cli.input.empty()) throw InvalidArgument("terrain: MAP_OR_RUN is required (a map cloud, a scan directory or a dump)");
  if (cli.out.empty()) throw InvalidArgument("terrain: --out DIR is required");
  const TraversabilityParams& tp = params.traversability;
  const ElevationMapParams ep = params.elevation_for_robot();
  const DynamicPointsParams& dynamic = params.dynamic;
  std::optional<OccupancyMap> octo;
  if (params.octomap) {
    OccupancyMapParams op;
    op.resolution = params.octomap_resolution;
    op.max_range = cli.max_range;
    octo.emplace(op);
  }
  const Input input = open_terrain_input(cli);
  fs::create_directories(cli.out);

  const auto t0 = std::chrono::steady_clock::now();
  ElevationMap elevation(ep);
  std::vector<Eigen::Vector3d> origins;
  std::vector<Transform> stands;  // T_map_scan of every scan: the robot's base there (--stand-radius)
  std::vector<double> update_ms;
  std::size_t points = 0, skipped = 0, max_points = 0, with_origin = 0, came_down = 0;
  double octomap_ms = 0.0;
  auto insert = [&](const Piece& p) {
    const auto a = std::chrono::steady_clock::now();
    const InsertStats st = p.origin ? elevation.insert(p.points.points, *p.origin) : elevation.insert(p.points.points);
    const auto b = std::chrono::steady_clock::now();
    update_ms.push_back(std::chrono::duration<double, std::milli>(b - a).count());
    if (octo) {
      if (p.origin)
        octo->insert_scan(p.points.points, *p.origin);
      else
        octo->insert_points(p.points.points);
      octomap_ms += std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - b).count();
    }
    if (p.origin) origins.push_back(*p.origin);
    if (p.T_map_scan) stands.push_back(*p.T_map_scan);
    points += st.inserted;
    skipped += st.skipped;
    if (p.origin) {
      with_origin += st.inserted;
      came_down += st.came_down;
    }
    max_points = std::max(max_points, p.points.size());
  };

  DynamicPointsResult dyn;
  double dynamic_ms = 0.0;
  bool filter = false;
  if (!params.remove_dynamic) {
    for (std::size_t k = 0; k < input.pieces; ++k) insert(input.get(k));  // streamed, one scan in memory
  } else {
    // The filter needs the beams of every scan: all pieces in memory first.
    std::vector<Piece> pieces;
    pieces.reserve(input.pieces);
    for (std::size_t k = 0; k < input.pieces; ++k) pieces.push_back(input.get(k));
    std::vector<ScanBeams> beams;
    for (const Piece& p : pieces)
      if (p.origin) beams.push_back({p.points.points, *p.origin});
    filter = beams.size() >= 2;
    if (filter) {
      const auto a = std::chrono::steady_clock::now();
      dyn = find_dynamic_points(beams, dynamic);
      dynamic_ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - a).count();
      std::size_t b = 0;
      for (Piece& p : pieces) {
        if (!p.origin) continue;
        const std::vector<std::uint8_t>& drop = dyn.dynamic[b++];
        std::vector<Point3f> kept;
        kept.reserve(p.points.points.size());
        for (std::size_t i = 0; i < p.points.points.size(); ++i)
          if (!drop[i]) kept.push_back(p.points.points[i]);
        p.points.points = std::move(kept);
      }
    }
    for (const Piece& p : pieces) insert(p);
  }
  const std::size_t stand_cells = fill_stand_footprints(elevation, stands, params.stand_radius);
  const ElevationGrid grid = elevation.grid(params.pad);
  const auto t1 = std::chrono::steady_clock::now();
  const TraversabilityGrid trav = compute_traversability(grid, tp);
  const double trav_ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t1).count();

  const fs::path out = cli.out;
  write_elevation_png(out / "elevation.png", grid, origins);
  write_traversability_png(out / "traversability.png", trav, origins);
  write_map_server(out / "traversability.pgm", out / "traversability.yaml", trav);
  write_raw_grid(out / "terrain.raw", out / "terrain.hdr", grid, trav);
  json stats = terrain_statistics(grid, trav);
  if (octo) {
    octo->write_binary(out / "occupancy.bt");
    octo->write_full(out / "occupancy.ot");
    const OccupancySummary s = octo->summary();
    stats["octomap"] = {{"resolution_m", params.octomap_resolution}, {"leaves", s.leaves},
                        {"occupied_leaves", s.occupied_leaves}, {"free_leaves", s.free_leaves},
                        {"free_space_by_ray_casting", s.scans > 0}, {"volume_occupied_m3", s.volume_occupied_m3},
                        {"volume_free_m3", s.volume_free_m3}, {"time_ms", octomap_ms}};
  }
  // The share of returns that came down onto a surface from the sensor origin. A scanner
  // above the ground sees most ground returns come down by degrees; near none do when the
  // scan frame's origin lies on the ground (3DTK's hannover1: the scanner is 1.1 m above
  // it), and then the height histogram has nothing to count (docs/terrain.md).
  const double down_share = with_origin > 0 ? static_cast<double>(came_down) / static_cast<double>(with_origin) : 0.0;
  stats["input"] = {{"path", cli.input},
                    {"kind", input.kind},
                    {"scans", input.pieces},
                    {"points_inserted", points},
                    {"points_skipped", skipped},
                    {"sensor_in_scan_m", cli.sensor_in_scan},
                    {"returns_from_above_share", with_origin > 0 ? json(down_share) : json(nullptr)}};
  stats["unseen_drops"] = {{"ceiling_walk_m", ep.ceiling_walk}, {"cells", trav.unseen_drop_cells}};
  stats["stand_footprints"] = {{"radius_m", params.stand_radius}, {"stops", stands.size()}, {"cells_filled", stand_cells}};
  stats["dynamic_points"] = {{"filtered", filter},
                             {"reason", filter ? "beams of other scans crossed them"
                                               : (params.remove_dynamic ? "fewer than two scans with origins" : "off (--remove-dynamic)")},
                             {"points_tested", dyn.points}, {"points_removed", dyn.removed},
                             {"beams_traced", dyn.beams_traced}, {"time_ms", dynamic_ms},
                             {"min_scans", dynamic.min_scans}, {"behind_margin_m", dynamic.behind_margin},
                             {"disc_radius_m", dynamic.disc_radius},
                             {"min_incidence_deg", dynamic.min_incidence_deg}};
  stats["robot"] = {{"max_step_height_m", tp.robot.max_step_height}, {"max_slope_deg", tp.robot.max_slope_deg},
                    {"footprint_radius_m", tp.robot.footprint_radius},
                    {"ground_clearance_m", tp.robot.ground_clearance}, {"height_m", tp.robot.height},
                    {"roughness_limit_m", tp.effective_roughness_limit()},
                    {"free_known_fraction", tp.free_known_fraction}};
  // Every key's effective value (file units, as docs/config.md's table): the run can be
  // repeated with --set from this alone.
  json& settings = stats["settings"];
  for (const config::Field& f : terrain_schema().fields()) {
    if (f.number) settings[f.key] = f.number(&params);
    else if (f.type == config::Type::kBool) settings[f.key] = f.get(&params) == "true";
    else settings[f.key] = f.get(&params);
  }
  stats["timing"] = {{"update_ms_median", median(update_ms)},
                     {"update_ms_max", update_ms.empty() ? 0.0 : *std::max_element(update_ms.begin(), update_ms.end())},
                     {"largest_scan_points", max_points},
                     {"traversability_ms", trav_ms},
                     {"total_ms", std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count()}};
  {
    std::ofstream f(out / "terrain.json");
    f << stats.dump(2) << "\n";
    if (!f) throw IoError("cannot write " + (out / "terrain.json").string());
  }
  const ClassCounts c = count_classes(trav);
  if (with_origin > 0 && down_share < kMinFromAboveShare)
    fmt::print(stderr,
               "terrain: warning: only {:.1f} % of the returns came down onto a surface from the sensor origin "
               "(--sensor-in-scan {} {} {}): is the sensor there? A scan frame on the ground needs the scanner's "
               "height, e.g. --sensor-in-scan 0 0 1.1 for 3DTK's hannover1 (docs/terrain.md)\n",
               100.0 * down_share, cli.sensor_in_scan[0], cli.sensor_in_scan[1], cli.sensor_in_scan[2]);
  if (filter)
    fmt::print("terrain: {} of {} points removed as dynamic (crossed by the beams of >= {} other scans; {:.0f} ms)\n",
               dyn.removed, dyn.points, dynamic.min_scans, dynamic_ms);
  fmt::print("terrain: {} {} ({} scans, {} points) -> {}x{} cells of {} m: {} free, {} risky, {} blocked, {} unknown\n",
             input.kind, cli.input, input.pieces, points, grid.nx, grid.ny, grid.cell_size, c.free, c.risky, c.blocked,
             c.unknown);
  fmt::print("wrote {}/elevation.png traversability.png traversability.pgm/.yaml terrain.raw/.hdr terrain.json{}\n",
             cli.out, octo ? " occupancy.bt/.ot" : "");
  return kExitOk;
}

}  // namespace terrain_cli

Action add_terrain_command(CLI::App& app) {
  using namespace terrain_cli;
  auto cli = std::make_shared<TerrainCli>();
  app.add_option("MAP_OR_RUN", cli->input,
                 "A map cloud file, a scan directory (with .pose/.frames or --poses), or a dump (rescuemap map --dump)");
  app.add_option("--profile", cli->profile,
                 "Terrain profile (a YAML of the keys of docs/config.md, \"Terrain\", e.g. what --print-config "
                 "writes; a robot profile is one too)");
  app.add_flag("--print-config", cli->print_config,
               "Print the effective settings (--profile, --robot, the flags, --set) as a terrain profile and exit");
  app.add_option("--robot", cli->robot, "Robot profile (profiles/robot-*.yaml); default: the built-in profile");
  app.add_option("--out", cli->out, "Output directory (created if missing; required unless --print-config)");
  app.add_option("--poses", cli->poses, "Trajectory of a scan directory (TUM or KITTI; T_map_scan per scan)");
  // The rest is bound to the TerrainParams keys: each flag's help shows the key, unit, range
  // and default from the schema, and a refused value names the flag and the key.
  ConfigFlags<TerrainParams>& f = cli->flags;
  f.option(app, "--cell", {"elevation.cell_size"});
  f.option(app, "--octomap-resolution", {"octomap.resolution"});
  f.flag(app, "!--no-octomap", "octomap.enabled",
         "Do not write the OctoMap (it takes most of the time on large runs; octomap.enabled = false)");
  app.add_option("--min-range", cli->min_range, "Scan points nearer the scanner are ignored (m, default 0)");
  app.add_option("--max-range", cli->max_range, "Scan points farther from the scanner are ignored (m, 0 = no limit)");
  app.add_option("--sensor-in-scan", cli->sensor_in_scan,
                 "Sensor origin in the scan frame, X Y Z in m (simulator: 0.17 0 0.45; 3dtk_dat: 0 0 0; hannover1, whose scan "
                 "frame lies on the ground: 0 0 1.1)")
      ->expected(3);
  f.option(app, "--pad", {"grid.pad"});
  f.flag(app, "--remove-dynamic", "dynamic.enabled",
         "Drop the points that the beams of other scans pass through (people, cars: docs/terrain.md); needs scan "
         "origins (a scan directory or a dump; dynamic.enabled)");
  f.option(app, "--dynamic-min-scans", {"dynamic.min_scans"});
  f.option(app, "--dynamic-margin", {"dynamic.behind_margin"});
  f.option(app, "--stand-radius", {"stand.radius"});
  f.option(app, "--free-known-fraction", {"traversability.free_known_fraction"},
           f.describe("traversability.free_known_fraction") + "; 0.75 with --stand-radius: docs/terrain.md");
  f.option(app, "--ceiling-walk", {"elevation.ceiling_walk"});
  f.option(app, "--threads", {"dynamic.threads"});
  f.set_option(app)->description(
      "KEY=VALUE: set any terrain key (docs/config.md, \"Terrain\"; robot.* over --robot), e.g. --set "
      "traversability.risky_fraction=0.6; after the other flags");
  return [cli] { return run_terrain(*cli); };
}

}  // namespace rescuemap::app
