// Terrain maps of the simulated arena against the truth (issue 17, docs/terrain.md).
// Simulates the arena with the RoboCup Rescue terrain elements (15° and 30°
// ramps, stepfield, pit, stair step), maps the run with metascan with the demo's
// settings (profiles/demo.yaml; its own registration errors in play: the map is
// placed in the world by one rigid transform, the trajectory's fit onto the truth
// as the demo's ATE does), builds the elevation grid scan by scan and compares,
// cell by cell, with the truth derived from the arena mesh: per 5 cm cell the
// map's own height rule applied to 5 × 5 ray-cast heights in it, judged by the
// same traversability code for the same robot.
//
// Usage: bench_terrain [seed=1] [out_dir=""] [grid_offset_m=0] [free_known_fraction]
//   out_dir: dumps of the run with the mapped and the true world-frame poses, for
//     `rescuemap terrain OUT/dump --sensor-in-scan 0.17 0 0.45`; truth.ply, the true
//     surface, one point per cell, for `rescuemap terrain OUT/truth.ply`; and the
//     diagnostics errors_{metascan,true}.png (where the classes disagree) and
//     cells_{metascan,true}.csv (every cell: classes, heights, patch statistics).
//   BENCH_TERRAIN_REUSE=1: the scans and poses from OUT/dump and OUT/dump_truth of an
//     earlier call (same seed) instead of simulating and mapping again.
//   BENCH_TERRAIN_ANCHOR_FIRST=1: place the map by the first stop's true pose instead.
//   BENCH_TERRAIN_LAYER_SHARE, BENCH_TERRAIN_LEAK_RATIO, BENCH_TERRAIN_CEILING_WALK (0: no
//   free-space ceilings, so no unseen drops): ElevationMapParams overrides.
//   BENCH_TERRAIN_WORST=1: print the largest surface-cell height errors.
//   BENCH_TERRAIN_STAND=R: fill the unseen ground within R m of each stop on the robot's
//   base plane (fill_stand_footprints, `terrain --stand-radius`).
//   BENCH_TERRAIN_ORACLE=1: per stop, the map's rotation error beside ICP against oracle
//     targets at the true poses (registration_oracle below).
//   BENCH_MAP_YAML: map profile keys over demo.yaml (e.g. "icp: {minimizer: gicp}").
//   BENCH_TERRAIN_BOUNDS="rmse_cm=2.2,free=85,...": check the headline figures (check_bounds
//     below lists the keys); exit 1 when one is missed (the CI test in bench/CMakeLists.txt).

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <numbers>
#include <sstream>
#include <tuple>
#include <stdexcept>
#include <string>
#include <vector>

#include "rescuemap/config/yaml.hpp"
#include "rescuemap/eval/trajectory_error.hpp"
#include "rescuemap/icp/icp.hpp"
#include "rescuemap/icp/normals.hpp"
#include "rescuemap/io/cloud_io.hpp"
#include "rescuemap/io/dump.hpp"
#include "rescuemap/io/png_image.hpp"
#include "rescuemap/mapping/mapper.hpp"
#include "rescuemap/mapping/mapper_schema.hpp"
#include "rescuemap/mapping/voxel_reduce.hpp"
#include "rescuemap/search/kdtree.hpp"
#include "rescuemap/sim/robot_run.hpp"
#include "rescuemap/terrain/elevation_map.hpp"
#include "rescuemap/terrain/stand_footprint.hpp"
#include "rescuemap/terrain/traversability.hpp"
#include "bench_args.hpp"
#include "map_config.hpp"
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
ElevationGrid truth_grid(const Arena& arena, double c, double band, double x0, double y0, int nx, int ny,
                         std::vector<bool>* edge) {
  ElevationGrid g = ElevationGrid::unknown(c, x0, y0, nx, ny);
  constexpr int n = 5;
  constexpr double eps = 0.002;
  for (int j = 0; j < ny; ++j)
    for (int i = 0; i < nx; ++i) {
      double hi = -std::numeric_limits<double>::infinity();
      bool all = true;
      std::array<double, n * n> zs{};
      for (int b = 0; b < n; ++b)
        for (int a = 0; a < n; ++a) {
          const double fx = -eps + (c + 2 * eps) * a / (n - 1), fy = -eps + (c + 2 * eps) * b / (n - 1);
          const double z = arena.ground_height(x0 + i * c + fx, y0 + j * c + fy, 3.0);
          if (!std::isfinite(z)) all = false;
          zs[static_cast<std::size_t>(b * n + a)] = z;
          hi = std::max(hi, z);
        }
      if (!all) continue;
      // The map's own height rule on the true surface: the mean of the samples within
      // surface_band of the highest (a step's top, a wall on the edge), not the
      // highest, which on a ramp of angle a lies c/2·tan a above the cell's middle.
      double top_sum = 0.0;
      int top_n = 0;
      for (double z : zs)
        if (z >= hi - band) {
          top_sum += z;
          ++top_n;
        }
      hi = top_sum / top_n;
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
  const std::vector<SimulatedStop>* stops = nullptr;
  TraversabilityParams tp;
  ElevationMapParams ep;
  double x0 = 0, y0 = 0;  // the window's corner in the map grid's (shifted) frame
  double shift = 0.0;     // m, the world's x and y in that frame are shifted by this
  int nx = 0, ny = 0;
  ElevationGrid truth;
  std::vector<bool> edge;
  TraversabilityGrid t_true;
  std::string out;  // diagnostics (error pictures, per-cell CSV) when not empty
};

// Where the classes and heights disagree, one 4 × 4 pixel square per cell, top row
// north: right calls pale (free green, risky orange, blocked pink), blocked called
// free red, free called blocked blue, free called risky yellow, risky called free
// magenta, risky called blocked cyan, blocked called risky brown, known in the truth
// but unknown in the map grey, not scored (true top >= 1 m) dark grey. And the cells
// as CSV (truth and map class, heights, patch statistics, measures) for a closer look.
void write_error_diagnostics(const Setup& su, const ElevationMap& map, const ElevationGrid& est,
                             const TraversabilityGrid& t_est, const std::string& tag) {
  constexpr int s = 4;
  RgbImage img(su.nx * s, su.ny * s, Rgb{255, 255, 255});
  std::FILE* csv = std::fopen((std::filesystem::path(su.out) / ("cells_" + tag + ".csv")).c_str(), "w");
  if (csv != nullptr)
    std::fprintf(csv, "i,j,x,y,truth_cls,map_cls,truth_h,map_h,count,min,max,mean,levels,slope,step,rough,t_slope,t_step,t_rough,"
                      "top_n,base_n,base_h,ceiling\n");
  for (int j = 0; j < su.ny; ++j)
    for (int i = 0; i < su.nx; ++i) {
      const std::size_t k = su.truth.index(i, j);
      Rgb c{255, 255, 255};
      const int tc = static_cast<int>(su.t_true.cls[k]), mc = static_cast<int>(t_est.cls[k]);
      if (!su.truth.known(k)) {
        c = {255, 255, 255};
      } else if (su.truth.height[k] >= 1.0f) {
        c = {80, 80, 80};
      } else if (mc == 0) {
        c = {160, 160, 160};
      } else if (tc == mc) {
        c = tc == 1 ? Rgb{200, 240, 200} : tc == 2 ? Rgb{250, 225, 180} : Rgb{240, 200, 210};
      } else if (tc == 3 && mc == 1) {
        c = {255, 0, 0};
      } else if (tc == 1 && mc == 3) {
        c = {0, 0, 255};
      } else if (tc == 1 && mc == 2) {
        c = {230, 200, 0};
      } else if (tc == 2 && mc == 1) {
        c = {200, 0, 200};
      } else if (tc == 2 && mc == 3) {
        c = {0, 180, 180};
      } else if (tc == 3 && mc == 2) {
        c = {140, 80, 20};
      } else {
        c = {255, 255, 255};  // truth unknown-class (footprint not known) cells
      }
      for (int b = 0; b < s; ++b)
        for (int a = 0; a < s; ++a) img.set(i * s + a, (su.ny - 1 - j) * s + b, c);
      if (csv != nullptr && su.truth.known(k)) {
        const Eigen::Vector2d ctr = est.center(i, j);
        const ElevationCell* cell = map.cell_at(ctr.x(), ctr.y());
        const SurfacePatch* g = cell != nullptr && cell->used > 0 ? &cell->ground() : nullptr;
        std::fprintf(csv, "%d,%d,%.3f,%.3f,%d,%d,%.4f,%.4f,%u,%.4f,%.4f,%.4f,%u,%.2f,%.4f,%.4f,%.2f,%.4f,%.4f,%u,%u,%.4f,%.4f\n",
                     i, j, ctr.x(), ctr.y(), tc, mc, su.truth.height[k], est.height[k], est.count[k], est.min[k],
                     est.max[k], est.mean[k], est.levels[k], t_est.slope_deg[k], t_est.step[k], t_est.roughness[k],
                     su.t_true.slope_deg[k], su.t_true.step[k], su.t_true.roughness[k], g ? g->top_count() : 0u,
                     g ? g->base_count() : 0u, g ? g->base_height() : 0.0, static_cast<double>(est.ceiling[k]));
      }
    }
  if (csv != nullptr) std::fclose(csv);
  write_png(std::filesystem::path(su.out) / ("errors_" + tag + ".png"), img);
}

// The headline figures of one evaluation (BENCH_TERRAIN_BOUNDS checks them).
struct Figures {
  double rmse_cm = 0.0;         // elevation RMSE on the surface cells
  double free_right = 0.0;      // % of the observed true-free cells called free
  double blocked_right = 0.0;   // % of the observed true-blocked cells called blocked
  double blocked_free = 0.0;    // % of them called free (the dangerous error)
  double free_blocked = 0.0;    // % of the observed true-free cells called blocked
  double update_ms = 0.0;       // median grid update per scan
};

// Builds the grid scan by scan from the given world-frame poses and compares it with the truth.
Figures evaluate(const Setup& su, const std::vector<Transform>& T_world_robot, const char* label, const std::string& tag) {
  Figures fig;
  ElevationMap map(su.ep);
  const Eigen::Vector3d sensor_in_robot(0.17, 0.0, 0.45);  // mount.hpp defaults: tilt axis + scanner offset
  std::vector<double> update_ms;
  std::size_t max_pts = 0;
  for (std::size_t i = 0; i < su.stops->size(); ++i) {
    // The map's cells lie at multiples of the cell size: the world is shifted by the
    // grid offset instead (the truth is sampled at the shifted cells, Setup::shift).
    const Transform T = Eigen::Translation3d(su.shift, su.shift, 0.0) * T_world_robot[i];
    const PointCloud world = transformed((*su.stops)[i].cloud, T);
    const double a = now_s();
    map.insert(world.points, T * sensor_in_robot);
    update_ms.push_back(1e3 * (now_s() - a));
    max_pts = std::max(max_pts, world.size());
  }
  // BENCH_TERRAIN_STAND=R: the ground under the robot at each stop (radius R) where no scan saw it.
  if (const char* env = std::getenv("BENCH_TERRAIN_STAND")) {
    std::vector<Transform> bases;
    for (std::size_t i = 0; i < su.stops->size(); ++i)
      bases.push_back(Eigen::Translation3d(su.shift, su.shift, 0.0) * T_world_robot[i]);
    std::printf("stand footprints: %zu cells filled\n", fill_stand_footprints(map, bases, std::atof(env)));
  }
  fig.update_ms = median(update_ms);
  std::printf("\n== %s ==\ngrid update per scan: median %.1f ms, max %.1f ms (scans of up to %zu points)\n", label,
              median(update_ms), *std::max_element(update_ms.begin(), update_ms.end()), max_pts);
  const ElevationGrid est = map.grid(su.x0, su.y0, su.nx, su.ny);
  const TraversabilityGrid t_est = compute_traversability(est, su.tp);
  if (!su.out.empty()) write_error_diagnostics(su, map, est, t_est, tag);

  // Elevation errors on the cells both know; "surface" cells: not next to a discontinuity.
  double se = 0.0, se_surf = 0.0;
  std::size_t n = 0, n_surf = 0;
  std::vector<double> abs_err;
  // Scored where the classes are (true top below 1 m, see below); the wall and block
  // tops above the sensor are never seen from the lanes and only in the "all" figure.
  double se_all = 0.0;
  std::size_t n_all = 0;
  for (std::size_t k = 0; k < est.size(); ++k) {
    if (!est.known(k) || !su.truth.known(k)) continue;
    const double e = static_cast<double>(est.height[k]) - su.truth.height[k];
    se_all += e * e;
    ++n_all;
    if (su.truth.height[k] >= 1.0f) continue;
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
      if (est.known(k) && su.truth.known(k) && !su.edge[k] && su.truth.height[k] < 1.0f)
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
  fig.rmse_cm = 100.0 * std::sqrt(se_surf / std::max<std::size_t>(n_surf, 1));
  std::printf("elevation RMSE: %.4f m on %zu surface cells (true top below 1 m, not next to a > 5 cm discontinuity), "
              "median |e| %.4f m; %.4f m on all %zu such cells; %.4f m on all %zu cells known in both (wall tops too)\n",
              std::sqrt(se_surf / std::max<std::size_t>(n_surf, 1)), n_surf, median(abs_err),
              std::sqrt(se / std::max<std::size_t>(n, 1)), n, std::sqrt(se_all / std::max<std::size_t>(n_all, 1)), n_all);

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
  fig.free_right = share(1, 1);
  fig.blocked_right = share(3, 3);
  fig.blocked_free = share(3, 1);
  fig.free_blocked = share(1, 3);
  std::printf("of the cells the map observed (known there):\n");
  std::printf("  free    cells right: %.2f %% (target >= 95 %%); observed %.1f %% of the true free cells\n", share(1, 1), coverage(1));
  std::printf("  risky   cells right: %.2f %%; observed %.1f %%\n", share(2, 2), coverage(2));
  std::printf("  blocked cells right: %.2f %% (target >= 98 %%); observed %.1f %%\n", share(3, 3), coverage(3));
  std::printf("  blocked called free: %zu cells = %.2f %% of the observed blocked cells (the dangerous error)\n", m[3][1],
              share(3, 1));
  std::printf("  free called blocked: %zu cells = %.2f %%; free called risky: %zu\n", m[1][3], share(1, 3), m[1][2]);

  // The same on the cells whose footprint the map saw: at least free_known_fraction of
  // the footprint's cells known (elsewhere a free cell is called risky by rule: its
  // footprint holds unseen ground, a shadow behind a ridge or a drop).
  const double r = su.tp.robot.footprint_radius, cs = est.cell_size;
  const int R = static_cast<int>(std::floor(r / cs + 1e-9));
  std::vector<std::pair<int, int>> disc;
  for (int dj = -R; dj <= R; ++dj)
    for (int di = -R; di <= R; ++di)
      if ((di * di + dj * dj) * cs * cs <= r * r + 1e-12) disc.emplace_back(di, dj);
  std::size_t ms[4][4] = {};
  for (int j = 0; j < su.ny; ++j)
    for (int i = 0; i < su.nx; ++i) {
      const std::size_t k = est.index(i, j);
      if (!su.truth.known(k) || su.truth.height[k] >= 1.0f || !est.known(k)) continue;
      std::size_t known = 0;
      for (const auto& [di, dj] : disc) {
        const int a = i + di, b = j + dj;
        if (a >= 0 && b >= 0 && a < su.nx && b < su.ny && est.known(est.index(a, b))) ++known;
      }
      if (static_cast<double>(known) < su.tp.free_known_fraction * static_cast<double>(disc.size())) continue;
      ++ms[static_cast<int>(su.t_true.cls[k])][static_cast<int>(t_est.cls[k])];
    }
  auto share_s = [&](int row, int col) {
    const std::size_t seen = ms[row][1] + ms[row][2] + ms[row][3];
    return seen ? 100.0 * static_cast<double>(ms[row][col]) / static_cast<double>(seen) : 0.0;
  };
  std::printf("of the cells whose footprint the map saw (>= %.2f known): %zu free, %zu blocked\n", su.tp.free_known_fraction,
              ms[1][1] + ms[1][2] + ms[1][3], ms[3][1] + ms[3][2] + ms[3][3]);
  std::printf("  free right %.2f %%, blocked right %.2f %%, blocked called free %zu (%.2f %%), free called blocked %zu "
              "(%.2f %%)\n", share_s(1, 1), share_s(3, 3), ms[3][1], share_s(3, 1), ms[1][3], share_s(1, 3));
  return fig;
}

// BENCH_TERRAIN_BOUNDS="rmse_cm=3.2,free=84,blocked=93.5,blocked_free=2,free_blocked=3.5,true_rmse_cm=2.2,update_ms=50":
// each given figure checked (a minimum for free / blocked, a maximum for the others; true_* on the
// true-pose run, the rest on the metascan poses). Returns the number of bounds missed (0: all held).
int check_bounds(const char* spec, const Figures& ms, const Figures& tp) {
  int missed = 0;
  std::string text(spec);
  std::size_t at = 0;
  while (at < text.size()) {
    const std::size_t end = std::min(text.find(',', at), text.size());
    const std::string item = text.substr(at, end - at);
    at = end + 1;
    const std::size_t eq = item.find('=');
    if (eq == std::string::npos) throw std::invalid_argument("BENCH_TERRAIN_BOUNDS: '" + item + "' is not KEY=VALUE");
    const std::string key = item.substr(0, eq);
    const double bound = rescuemap::bench::parse_number<double>(item.substr(eq + 1).c_str(), "BENCH_TERRAIN_BOUNDS", -1e9, 1e9);
    const bool on_true = key.rfind("true_", 0) == 0;
    const Figures& f = on_true ? tp : ms;
    const std::string k = on_true ? key.substr(5) : key;
    double v = 0.0;
    bool is_min = false;
    if (k == "rmse_cm") v = f.rmse_cm;
    else if (k == "free") { v = f.free_right; is_min = true; }
    else if (k == "blocked") { v = f.blocked_right; is_min = true; }
    else if (k == "blocked_free") v = f.blocked_free;
    else if (k == "free_blocked") v = f.free_blocked;
    else if (k == "update_ms") v = f.update_ms;
    else throw std::invalid_argument("BENCH_TERRAIN_BOUNDS: unknown key '" + key + "'");
    const bool ok = is_min ? v >= bound : v <= bound;
    std::printf("bound %-18s %s %8.3f: %8.3f %s\n", key.c_str(), is_min ? ">=" : "<=", bound, v, ok ? "ok" : "MISSED");
    if (!ok) ++missed;
  }
  return missed;
}

// The mapping's settings: profiles/demo.yaml, the file `rescuemap demo` carries compiled
// in; BENCH_MAP_YAML: profile keys over it, e.g. "icp: {minimizer: gicp}".
MapperParams demo_mapper_params() {
  app::MapConfig config;
  app::load_map_profile(std::filesystem::path(RESCUEMAP_PROFILES_DIR) / "demo.yaml", config);
  if (const char* extra = std::getenv("BENCH_MAP_YAML")) app::apply_map_yaml_text(extra, config, "BENCH_MAP_YAML");
  return config.mapper;
}

// BENCH_TERRAIN_ORACLE=1: where the map's rotation error comes from. Per stop: the map's
// error after the fit (rotation, and tilt: the angle between the true and the mapped z
// axes), and ICP with the mapping's settings (the reduced scan, point-to-plane normals
// from 10 neighbours) against two oracle targets at the true poses: every other scan (what
// the data and the minimiser allow), and the scans before it (what a sequential map could
// give at best), started from the odometry's step after the true pose of the stop before.
void registration_oracle(const std::vector<SimulatedStop>& stops, const std::vector<Transform>& mapped,
                         const MapperParams& mp) {
  const auto tilt_deg = [](const Transform& a, const Transform& b) {
    const double c = std::clamp(a.linear().col(2).dot(b.linear().col(2)), -1.0, 1.0);
    return std::acos(c) * 180.0 / std::numbers::pi;
  };
  std::vector<std::vector<Point3f>> reduced;
  for (const SimulatedStop& s : stops) reduced.push_back(voxel_reduce(s.cloud, mp.voxel).points);
  std::vector<double> map_rot, all_rot, prefix_rot;
  std::printf("registration oracle (rotation / tilt error in deg, %s ICP from the true pose / odometry):\n",
              minimizer_name(mp.icp.minimizer).c_str());
  for (std::size_t i = 0; i < stops.size(); ++i) {
    const Transform& T_true = stops[i].T_world_robot_true;
    double res[2][2] = {{0, 0}, {0, 0}};
    for (int prefix = 0; prefix < 2; ++prefix) {
      if (prefix == 1 && i == 0) continue;
      std::vector<Point3f> target;
      for (std::size_t j = 0; j < stops.size(); ++j) {
        if (j == i || (prefix == 1 && j > i)) continue;
        const Eigen::Affine3f T = stops[j].T_world_robot_true.cast<float>();
        for (const Point3f& p : reduced[j]) target.push_back(T * p);
      }
      KdTree tree;
      tree.build(target);
      const std::vector<Point3f> normals = estimate_normals(target, tree, NormalParams{});
      RegistrationTarget rt;
      rt.index = &tree;
      rt.points = target;
      rt.normals = normals;
      IcpParams ip = mp.icp;
      ip.threads = 2;
      const Transform init =
          prefix == 0 ? T_true
                      : stops[i - 1].T_world_robot_true * (stops[i - 1].T_odom_robot.inverse() * stops[i].T_odom_robot);
      const IcpResult r = icp(rt, reduced[i], init, ip);
      res[prefix][0] = rotation_angle(T_true.inverse() * r.T_target_source) * 180.0 / std::numbers::pi;
      res[prefix][1] = tilt_deg(T_true, r.T_target_source);
    }
    const double m_rot = rotation_angle(T_true.inverse() * mapped[i]) * 180.0 / std::numbers::pi;
    map_rot.push_back(m_rot);
    all_rot.push_back(res[0][0]);
    if (i > 0) prefix_rot.push_back(res[1][0]);
    std::printf("  stop %2zu: map %.2f / %.2f   vs all others %.3f / %.3f   vs the stops before %.3f / %.3f\n", i,
                m_rot, tilt_deg(T_true, mapped[i]), res[0][0], res[0][1], res[1][0], res[1][1]);
  }
  std::printf("  median rotation error: map %.2f deg, against all other scans %.3f deg, against the stops before %.3f deg\n",
              median(map_rot), median(all_rot), median(prefix_rot));
}
}  // namespace

int run(int argc, char** argv) {
  using rescuemap::bench::positional;
  const int seed = positional(argc, argv, 1, "seed", 1, 0, 1000000);
  const std::string out = argc > 2 ? argv[2] : "";
  // Grid offset in m: 0 puts the arena's walls on cell edges, 0.025 in the middle of cells.
  const double offset = positional(argc, argv, 3, "grid_offset_m", 0.0, -1.0, 1.0);
  // TraversabilityParams::free_known_fraction (the default unless given).
  const double free_known =
      positional(argc, argv, 4, "free_known_fraction", TraversabilityParams{}.free_known_fraction, 0.05, 1.0);
  namespace fs = std::filesystem;
  SimulationParams sim;
  sim.arena.steep_ramps = true;
  sim.arena.pit_and_step = true;
  sim.threads = 2;
  const double t0 = now_s();
  const RobotRun run(sim, static_cast<std::uint64_t>(seed));
  // BENCH_TERRAIN_REUSE=1 with OUT_DIR: the scans and both pose sets from the dumps an
  // earlier call wrote there (same seed), instead of simulating and mapping again.
  const bool reuse = !out.empty() && std::getenv("BENCH_TERRAIN_REUSE") != nullptr && is_dump(fs::path(out) / "dump") &&
                     is_dump(fs::path(out) / "dump_truth");
  std::vector<SimulatedStop> stops;
  std::vector<Transform> mapped, truth_poses;
  if (reuse) {
    const DumpContents dm = read_dump(fs::path(out) / "dump"), dt = read_dump(fs::path(out) / "dump_truth");
    if (dm.scans.size() != run.num_stops() || dm.pose_updates.empty() || dt.pose_updates.empty()) {
      std::fprintf(stderr, "error: %s/dump is not a run of seed %d (%zu scans, %zu expected)\n", out.c_str(), seed,
                   dm.scans.size(), run.num_stops());
      return 2;
    }
    for (std::size_t i = 0; i < dm.scans.size(); ++i) {
      SimulatedStop st;
      st.index = dm.scans[i].index;
      st.stamp = dm.scans[i].stamp;
      st.cloud = dm.scans[i].cloud;
      st.T_odom_robot = dm.scans[i].T_odom_scan;
      st.T_world_robot_true = dt.pose_updates.back().poses.at(i).second;
      stops.push_back(std::move(st));
      mapped.push_back(dm.pose_updates.back().poses.at(i).second);
      truth_poses.push_back(stops.back().T_world_robot_true);
    }
    std::printf("reused %zu stops (seed %d) and their poses from %s\n", stops.size(), seed, out.c_str());
  } else {
    for (std::size_t i = 0; i < run.num_stops(); ++i) stops.push_back(run.stop(i));
    std::printf("simulated %zu stops (seed %d) in %.1f s\n", stops.size(), seed, now_s() - t0);
    // Metascan with the demo's settings (demo_mapper_params).
    MapperParams mp = demo_mapper_params();
    mp.strategy = Strategy::kMetascan;
    mp.icp.threads = 2;
    mp.threads = 2;
    const double t1 = now_s();
    Mapper mapper(mp);
    for (const SimulatedStop& s : stops) mapper.add_scan(ScanInput{s.cloud, s.T_odom_robot, s.stamp});
    mapper.finish();
    std::vector<Transform> est;
    for (std::size_t i = 0; i < stops.size(); ++i) {
      est.push_back(mapper.pose(static_cast<int>(i)));
      truth_poses.push_back(stops[i].T_world_robot_true);
    }
    // The map frame is the first scan's; placing it in the world needs a choice of
    // frame only (a rigid transform of the whole map: every registration error stays).
    // The demo's convention (its ATE, Sturm et al. 2012): the rigid fit of the whole
    // trajectory onto the truth (Umeyama 1991). Anchoring at the first stop instead
    // (BENCH_TERRAIN_ANCHOR_FIRST=1) puts all the drift at the far end of the loop.
    TrajectoryErrorParams ep_ate;
    ep_ate.alignment = Alignment::kSe3;
    const TrajectoryErrorResult fit = trajectory_error(est, truth_poses, associate_by_index(est.size(), est.size()), ep_ate);
    const Transform T_world_map_first = stops[0].T_world_robot_true * est[0].inverse();
    double ate2_first = 0.0;
    for (std::size_t i = 0; i < stops.size(); ++i)
      ate2_first += ((T_world_map_first * est[i]).translation() - truth_poses[i].translation()).squaredNorm();
    const bool anchor_first = std::getenv("BENCH_TERRAIN_ANCHOR_FIRST") != nullptr;
    const Transform T_world_map = anchor_first ? T_world_map_first : fit.T_reference_estimate;
    for (const Transform& T : est) mapped.push_back(T_world_map * T);
    std::printf("metascan (profiles/demo.yaml): %.1f s; position RMSE vs truth: %.3f m after the rigid fit "
                "(ATE, %.2f deg), %.3f m anchored at stop 0 (no fit); placed by %s\n",
                now_s() - t1, fit.ate_trans.rmse, fit.ate_rot.rmse, std::sqrt(ate2_first / static_cast<double>(stops.size())),
                anchor_first ? "stop 0" : "the fit");
  }

  Setup su;
  su.stops = &stops;
  su.out = out;
  su.tp.free_known_fraction = free_known;
  su.ep = elevation_params_for(su.tp.robot);  // the default robot = profiles/robot-kurt3d.yaml
  if (const char* v = std::getenv("BENCH_TERRAIN_LAYER_SHARE"))
    su.ep.min_layer_share = rescuemap::bench::parse_number<double>(v, "BENCH_TERRAIN_LAYER_SHARE", 0.0, 1.0);
  if (const char* v = std::getenv("BENCH_TERRAIN_LEAK_RATIO"))
    su.ep.leak_ratio = rescuemap::bench::parse_number<double>(v, "BENCH_TERRAIN_LEAK_RATIO", 1.0, 1000.0);
  if (const char* v = std::getenv("BENCH_TERRAIN_CEILING_WALK"))
    su.ep.ceiling_walk = rescuemap::bench::parse_number<double>(v, "BENCH_TERRAIN_CEILING_WALK", 0.0, 100.0);
  const ArenaParams& ap = sim.arena;
  const double c = su.ep.cell_size;
  su.x0 = -ap.path_width - ap.wall_thickness;
  su.y0 = su.x0;
  su.shift = offset;
  su.nx = static_cast<int>(std::ceil((ap.middle_length() + 2 * (ap.path_width + ap.wall_thickness)) / c));
  su.ny = static_cast<int>(std::ceil((ap.block_width + 2 * (ap.path_width + ap.wall_thickness)) / c));
  // Truth cell (i, j) is map cell (i, j): the world square shifted back by the offset.
  su.truth = truth_grid(run.arena(), c, su.ep.surface_band, su.x0 - su.shift, su.y0 - su.shift, su.nx, su.ny, &su.edge);
  su.t_true = compute_traversability(su.truth, su.tp);
  std::printf("grid %d x %d cells of %.2f m from (%.3f, %.3f)\n", su.nx, su.ny, c, su.x0, su.y0);
  if (!out.empty()) fs::create_directories(out);

  const Figures f_map = evaluate(su, mapped, "metascan poses (its registration errors in play)", "metascan");
  const Figures f_true = evaluate(su, truth_poses, "true poses (the terrain code alone)", "true");
  if (std::getenv("BENCH_TERRAIN_ORACLE") != nullptr) registration_oracle(stops, mapped, demo_mapper_params());
  const char* bounds = std::getenv("BENCH_TERRAIN_BOUNDS");
  const int missed = bounds != nullptr ? check_bounds(bounds, f_map, f_true) : 0;

  if (!out.empty() && !reuse) {
    // The run as a dump with world-frame poses, for `rescuemap terrain`.
    DumpWriter w(fs::path(out) / "dump");
    DumpPoses poses{1, {}};
    for (std::size_t i = 0; i < stops.size(); ++i) {
      w.write_scan(DumpScan{static_cast<int>(i), stops[i].stamp, stops[i].T_odom_robot, stops[i].cloud});
      poses.poses.emplace_back(static_cast<int>(i), mapped[i]);
    }
    w.write_poses(poses);
    w.close();
    // The truth as a dump too: the same scans at their true poses (a reference picture).
    DumpWriter wt(fs::path(out) / "dump_truth");
    DumpPoses true_poses{2, {}};
    for (std::size_t i = 0; i < stops.size(); ++i) {
      wt.write_scan(DumpScan{static_cast<int>(i), stops[i].stamp, stops[i].T_odom_robot, stops[i].cloud});
      true_poses.poses.emplace_back(static_cast<int>(i), truth_poses[i]);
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
    write_cloud(fs::path(out) / "truth.ply", surface);
    std::printf("\nwrote %s/dump and %s/dump_truth\n", out.c_str(), out.c_str());
  }
  if (missed > 0) std::fprintf(stderr, "bench_terrain: %d bound(s) of BENCH_TERRAIN_BOUNDS missed\n", missed);
  return missed > 0 ? 1 : 0;
}

int main(int argc, char** argv) { return rescuemap::bench::guarded_main(argc, argv, run); }
