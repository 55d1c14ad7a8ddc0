// Terrain maps of the simulated arena against the truth (issue 17, docs/terrain.md).
// Simulates the arena with the RoboCup Rescue terrain elements (15° and 30°
// ramps, stepfield, pit, stair step), maps the run with metascan (its own
// registration errors in play: the map is placed in the world only by the first
// stop's true pose, as an operator who knows where the robot started would),
// builds the elevation grid scan by scan and compares, cell by cell, with the
// truth derived from the arena mesh: the true top surface of each 5 cm cell
// (the highest of 4 × 4 ray-cast heights in it), judged by the same
// traversability code for the same robot.
//
// Usage: bench_terrain [seed=1] [out_dir=""] [grid_offset_m=0] [free_known_fraction]   (out_dir: dumps of
// the run with the mapped and the true world-frame poses, for `rescuemap terrain
// OUT/dump --sensor-in-scan 0.17 0 0.45`, and truth.ply: the true surface, one
// point per cell, for `rescuemap terrain OUT/truth.ply`)

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <map>
#include <tuple>
#include <string>
#include <vector>

#include "rescuemap/io/cloud_io.hpp"
#include "rescuemap/io/dump.hpp"
#include "rescuemap/mapping/mapper.hpp"
#include "rescuemap/sim/robot_run.hpp"
#include "rescuemap/terrain/elevation_map.hpp"
#include "rescuemap/terrain/traversability.hpp"
#include "bench_args.hpp"
#include "bench_stats.hpp"

using namespace rescuemap;

namespace {

using rescuemap::bench::median;
using rescuemap::bench::now_s;

// The true top surface per cell from the mesh: the highest of 5 × 5 downward
// ray casts on a lattice over the closed cell, edges included and widened by
// 2 mm, so that a wall face lying exactly on a cell edge (the arena's sizes are
// multiples of 5 cm) belongs to both cells it touches, as its scan points do.
// `edge` marks cells next to a discontinuity of the truth (a neighbour more
// than 5 cm higher or lower: step edges, wall feet), where a 5 cm grid cannot
// be right to the centimetre.
ElevationGrid truth_grid(const Arena& arena, double c, double x0, double y0, int nx, int ny, std::vector<bool>* edge) {
  ElevationGrid g = ElevationGrid::unknown(c, x0, y0, nx, ny);
  constexpr int n = 5;
  constexpr double eps = 0.002;
  for (int j = 0; j < ny; ++j)
    for (int i = 0; i < nx; ++i) {
      double hi = -std::numeric_limits<double>::infinity();
      bool all = true;
      for (int b = 0; b < n; ++b)
        for (int a = 0; a < n; ++a) {
          const double fx = -eps + (c + 2 * eps) * a / (n - 1), fy = -eps + (c + 2 * eps) * b / (n - 1);
          const double z = arena.ground_height(x0 + i * c + fx, y0 + j * c + fy, 3.0);
          if (!std::isfinite(z)) all = false;
          hi = std::max(hi, z);
        }
      if (!all) continue;
      const std::size_t k = g.index(i, j);
      g.height[k] = g.min[k] = g.max[k] = g.mean[k] = static_cast<float>(hi);
      g.variance[k] = 0.0f;
      g.count[k] = 1;
      g.levels[k] = 1;
    }
  edge->assign(g.size(), false);
  for (int j = 0; j < ny; ++j)
    for (int i = 0; i < nx; ++i)
      for (int dj = -1; dj <= 1; ++dj)
        for (int di = -1; di <= 1; ++di) {
          const int a = i + di, b = j + dj;
          if (a < 0 || b < 0 || a >= nx || b >= ny) continue;
          const std::size_t k = g.index(i, j), m = g.index(a, b);
          if (g.known(k) && g.known(m) && std::abs(g.height[k] - g.height[m]) > 0.05f) (*edge)[k] = true;
        }
  return g;
}

struct Setup {
  const RobotRun* run = nullptr;
  const std::vector<SimulatedStop>* stops = nullptr;
  TraversabilityParams tp;
  ElevationMapParams ep;
  double x0 = 0, y0 = 0;
  int nx = 0, ny = 0;
  ElevationGrid truth;
  std::vector<bool> edge;
  TraversabilityGrid t_true;
};

// Builds the grid scan by scan from the given world-frame poses and compares it with the truth.
void evaluate(const Setup& su, const std::vector<Transform>& T_world_robot, const char* label) {
  ElevationMap map(su.ep);
  const Eigen::Vector3d sensor_in_robot(0.17, 0.0, 0.45);  // mount.hpp defaults: tilt axis + scanner offset
  std::vector<double> update_ms;
  std::size_t max_pts = 0;
  for (std::size_t i = 0; i < su.stops->size(); ++i) {
    const PointCloud world = transformed((*su.stops)[i].cloud, T_world_robot[i]);
    const double a = now_s();
    map.insert(world.points, T_world_robot[i] * sensor_in_robot);
    update_ms.push_back(1e3 * (now_s() - a));
    max_pts = std::max(max_pts, world.size());
  }
  std::printf("\n== %s ==\ngrid update per scan: median %.1f ms, max %.1f ms (scans of up to %zu points)\n", label,
              median(update_ms), *std::max_element(update_ms.begin(), update_ms.end()), max_pts);
  const ElevationGrid est = map.grid(su.x0, su.y0, su.nx, su.ny);
  const TraversabilityGrid t_est = compute_traversability(est, su.tp);

  // Elevation errors on the cells both know; "surface" cells: not next to a discontinuity.
  double se = 0.0, se_surf = 0.0;
  std::size_t n = 0, n_surf = 0;
  std::vector<double> abs_err;
  for (std::size_t k = 0; k < est.size(); ++k) {
    if (!est.known(k) || !su.truth.known(k)) continue;
    const double e = static_cast<double>(est.height[k]) - su.truth.height[k];
    se += e * e;
    ++n;
    if (!su.edge[k]) {
      se_surf += e * e;
      abs_err.push_back(std::abs(e));
      ++n_surf;
    }
  }
  if (std::getenv("BENCH_TERRAIN_WORST") != nullptr) {  // diagnostics: the largest surface-cell errors
    std::vector<std::pair<double, std::size_t>> worst;
    for (std::size_t k = 0; k < est.size(); ++k)
      if (est.known(k) && su.truth.known(k) && !su.edge[k])
        worst.emplace_back(std::abs(static_cast<double>(est.height[k]) - su.truth.height[k]), k);
    std::sort(worst.rbegin(), worst.rend());
    for (std::size_t q = 0; q < std::min<std::size_t>(worst.size(), 12); ++q) {
      const std::size_t k = worst[q].second;
      const Eigen::Vector2d ctr = est.center(static_cast<int>(k % static_cast<std::size_t>(su.nx)),
                                             static_cast<int>(k / static_cast<std::size_t>(su.nx)));
      std::printf("  worst: (%.3f, %.3f) map %.3f [%.3f, %.3f] n=%u levels=%u truth %.3f\n", ctr.x(), ctr.y(),
                  est.height[k], est.min[k], est.max[k], est.count[k], est.levels[k], su.truth.height[k]);
    }
  }
  std::printf("elevation RMSE: %.4f m on %zu surface cells (not next to a > 5 cm discontinuity), median |e| %.4f m; "
              "%.4f m on all %zu cells known in both\n",
              std::sqrt(se_surf / std::max<std::size_t>(n_surf, 1)), n_surf, median(abs_err),
              std::sqrt(se / std::max<std::size_t>(n, 1)), n);

  // Confusion: rows truth, columns map.
  std::size_t m[4][4] = {};
  // Only where the robot could be: cells whose true top is below 1 m (lanes, ramps, stepfield, pit, step),
  // not the tops of walls and blocks (the blocks' roofs are flat, "free" and never seen from below).
  for (std::size_t k = 0; k < t_est.size(); ++k)
    if (su.truth.known(k) && su.truth.height[k] < 1.0f) ++m[static_cast<int>(su.t_true.cls[k])][static_cast<int>(t_est.cls[k])];
  const char* names[4] = {"unknown", "free", "risky", "blocked"};
  std::printf("%-14s %9s %9s %9s %9s\n", "truth \\ map", names[0], names[1], names[2], names[3]);
  for (int r = 1; r < 4; ++r) std::printf("%-14s %9zu %9zu %9zu %9zu\n", names[r], m[r][0], m[r][1], m[r][2], m[r][3]);
  auto share = [&](int r, int col) {
    const std::size_t seen = m[r][1] + m[r][2] + m[r][3];
    return seen ? 100.0 * static_cast<double>(m[r][col]) / static_cast<double>(seen) : 0.0;
  };
  auto coverage = [&](int r) {
    const std::size_t all = m[r][0] + m[r][1] + m[r][2] + m[r][3];
    return all ? 100.0 * static_cast<double>(m[r][1] + m[r][2] + m[r][3]) / static_cast<double>(all) : 0.0;
  };
  // Where the two errors are, in 0.5 m bins (the five largest bins each).
  for (const auto& [from, to, what] : {std::tuple{3, 1, "blocked called free"}, std::tuple{1, 3, "free called blocked"}}) {
    std::map<std::pair<int, int>, int> bins;
    for (std::size_t k = 0; k < t_est.size(); ++k)
      if (su.truth.known(k) && su.truth.height[k] < 1.0f && static_cast<int>(su.t_true.cls[k]) == from &&
          static_cast<int>(t_est.cls[k]) == to) {
        const int i = static_cast<int>(k % static_cast<std::size_t>(su.nx)), j = static_cast<int>(k / static_cast<std::size_t>(su.nx));
        const Eigen::Vector2d ctr = est.center(i, j);
        ++bins[{static_cast<int>(std::floor(ctr.x() / 0.5)), static_cast<int>(std::floor(ctr.y() / 0.5))}];
      }
    std::vector<std::pair<int, std::pair<int, int>>> top;
    for (const auto& [b, cnt] : bins) top.emplace_back(cnt, b);
    std::sort(top.rbegin(), top.rend());
    std::printf("  %s, largest 0.5 m bins (x, y corner: cells):", what);
    for (std::size_t q = 0; q < std::min<std::size_t>(top.size(), 5); ++q)
      std::printf(" (%.1f, %.1f): %d", 0.5 * top[q].second.first, 0.5 * top[q].second.second, top[q].first);
    std::printf("\n");
  }
  std::printf("of the cells the map observed (known there):\n");
  std::printf("  free    cells right: %.2f %% (target >= 95 %%); observed %.1f %% of the true free cells\n", share(1, 1), coverage(1));
  std::printf("  risky   cells right: %.2f %%; observed %.1f %%\n", share(2, 2), coverage(2));
  std::printf("  blocked cells right: %.2f %% (target >= 98 %%); observed %.1f %%\n", share(3, 3), coverage(3));
  std::printf("  blocked called free: %zu cells = %.2f %% of the observed blocked cells (the dangerous error)\n", m[3][1],
              share(3, 1));
  std::printf("  free called blocked: %zu cells = %.2f %%; free called risky: %zu\n", m[1][3], share(1, 3), m[1][2]);
}

}  // namespace

int main(int argc, char** argv) {
  const int seed = rescuemap::bench::positional(argc, argv, 1, "seed", 1, 0, 1000000);
  const std::string out = argc > 2 ? argv[2] : "";
  // Grid offset in m: 0 puts the arena's walls on cell edges, 0.025 in the middle of cells.
  const double offset = argc > 3 ? std::atof(argv[3]) : 0.0;
  // TraversabilityParams::free_known_fraction (the default unless given).
  const double free_known = argc > 4 ? std::atof(argv[4]) : TraversabilityParams{}.free_known_fraction;
  SimulationParams sim;
  sim.arena.steep_ramps = true;
  sim.arena.pit_and_step = true;
  sim.threads = 2;
  const double t0 = now_s();
  const RobotRun run(sim, static_cast<std::uint64_t>(seed));
  std::vector<SimulatedStop> stops;
  for (std::size_t i = 0; i < run.num_stops(); ++i) stops.push_back(run.stop(i));
  std::printf("simulated %zu stops (seed %d) in %.1f s\n", stops.size(), seed, now_s() - t0);

  // Metascan with the demo's settings (apps/rescuemap/demo_command.cpp).
  MapperParams mp;
  mp.strategy = Strategy::kMetascan;
  mp.voxel.size = 0.05;
  mp.icp.max_dist = 0.25;
  mp.icp.shrink = 0.93;
  mp.icp.min_dist = 0.05;
  mp.icp.max_iterations = 150;
  mp.rejection.max_jump_rotation_deg = 120.0;
  mp.sparse_map.min_dist = 0.03;
  mp.icp.threads = 2;
  mp.threads = 2;
  const double t1 = now_s();
  Mapper mapper(mp);
  for (const SimulatedStop& s : stops) mapper.add_scan(ScanInput{s.cloud, s.T_odom_robot, s.stamp});
  mapper.finish();
  const Transform T_world_map = stops[0].T_world_robot_true * mapper.pose(0).inverse();
  double ate2 = 0.0;
  for (std::size_t i = 0; i < stops.size(); ++i)
    ate2 += ((T_world_map * mapper.pose(static_cast<int>(i))).translation() - stops[i].T_world_robot_true.translation())
                .squaredNorm();
  std::printf("metascan: %.1f s, position RMSE vs truth (anchored at stop 0, no fit) %.3f m\n", now_s() - t1,
              std::sqrt(ate2 / static_cast<double>(stops.size())));

  Setup su;
  su.run = &run;
  su.stops = &stops;
  su.tp.free_known_fraction = free_known;
  su.ep.overhang_gap = su.tp.robot.height;  // the default robot = profiles/robot-kurt3d.yaml
  const ArenaParams& ap = sim.arena;
  const double c = su.ep.cell_size;
  su.x0 = -ap.path_width - ap.wall_thickness + offset;
  su.y0 = su.x0;
  su.nx = static_cast<int>(std::ceil((ap.middle_length() + 2 * (ap.path_width + ap.wall_thickness)) / c));
  su.ny = static_cast<int>(std::ceil((ap.block_width + 2 * (ap.path_width + ap.wall_thickness)) / c));
  su.truth = truth_grid(run.arena(), c, su.x0, su.y0, su.nx, su.ny, &su.edge);
  su.t_true = compute_traversability(su.truth, su.tp);
  std::printf("grid %d x %d cells of %.2f m from (%.3f, %.3f)\n", su.nx, su.ny, c, su.x0, su.y0);

  std::vector<Transform> mapped, truth_poses;
  for (std::size_t i = 0; i < stops.size(); ++i) {
    mapped.push_back(T_world_map * mapper.pose(static_cast<int>(i)));
    truth_poses.push_back(stops[i].T_world_robot_true);
  }
  evaluate(su, mapped, "metascan poses (its registration errors in play)");
  evaluate(su, truth_poses, "true poses (the terrain code alone)");

  if (!out.empty()) {
    // The run as a dump with world-frame poses, for `rescuemap terrain`.
    DumpWriter w(std::filesystem::path(out) / "dump");
    DumpPoses poses{1, {}};
    for (std::size_t i = 0; i < stops.size(); ++i) {
      w.write_scan(DumpScan{static_cast<int>(i), stops[i].stamp, stops[i].T_odom_robot, stops[i].cloud});
      poses.poses.emplace_back(static_cast<int>(i), T_world_map * mapper.pose(static_cast<int>(i)));
    }
    w.write_poses(poses);
    DumpPoses true_poses{2, {}};
    w.close();
    // The truth as a dump too: the same scans at their true poses (a reference picture).
    DumpWriter wt(std::filesystem::path(out) / "dump_truth");
    for (std::size_t i = 0; i < stops.size(); ++i) {
      wt.write_scan(DumpScan{static_cast<int>(i), stops[i].stamp, stops[i].T_odom_robot, stops[i].cloud});
      true_poses.poses.emplace_back(static_cast<int>(i), stops[i].T_world_robot_true);
    }
    wt.write_poses(true_poses);
    wt.close();
    PointCloud surface;
    for (int j = 0; j < su.ny; ++j)
      for (int i = 0; i < su.nx; ++i)
        if (su.truth.known(su.truth.index(i, j))) {
          const Eigen::Vector2d ctr = su.truth.center(i, j);
          surface.points.emplace_back(static_cast<float>(ctr.x()), static_cast<float>(ctr.y()),
                                      su.truth.height[su.truth.index(i, j)]);
        }
    write_cloud(std::filesystem::path(out) / "truth.ply", surface);
    std::printf("\nwrote %s/dump and %s/dump_truth\n", out.c_str(), out.c_str());
  }
  return 0;
}
