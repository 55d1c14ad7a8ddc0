#include "rescuemap/terrain/traversability.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include <Eigen/Dense>

#include "rescuemap/core/error.hpp"
#include "rescuemap/terrain/terrain_schema.hpp"

namespace rescuemap {

const char* terrain_class_name(TerrainClass c) {
  switch (c) {
    case TerrainClass::kFree: return "free";
    case TerrainClass::kRisky: return "risky";
    case TerrainClass::kBlocked: return "blocked";
    default: return "unknown";
  }
}

void TraversabilityParams::validate() const {
  robot.validate();
  config::check(traversability_schema(), *this);  // robot.* and traversability.* (terrain_schema.hpp)
  if (weight_slope + weight_step + weight_roughness <= 0.0)
    throw InvalidArgument("traversability: the cost weights must not all be 0");
}

ElevationMapParams elevation_params_for(const RobotProfile& robot, ElevationMapParams base) {
  base.overhang_gap = robot.height;
  return base;
}

ClassCounts count_classes(const TraversabilityGrid& g) {
  ClassCounts n;
  for (TerrainClass c : g.cls) {
    if (c == TerrainClass::kFree) ++n.free;
    else if (c == TerrainClass::kRisky) ++n.risky;
    else if (c == TerrainClass::kBlocked) ++n.blocked;
    else ++n.unknown;
  }
  return n;
}

TraversabilityGrid compute_traversability(const ElevationGrid& e, const TraversabilityParams& params) {
  params.validate();
  if (e.nx < 1 || e.ny < 1 || e.height.size() != e.size() || e.count.size() != e.size() || !(e.cell_size > 0.0))
    throw InvalidArgument("traversability: the elevation grid is inconsistent (size or cell size)");
  const int nx = e.nx, ny = e.ny;
  const double c = e.cell_size;
  const float nan = std::numeric_limits<float>::quiet_NaN();
  TraversabilityGrid t;
  t.cell_size = c;
  t.x0 = e.x0;
  t.y0 = e.y0;
  t.nx = nx;
  t.ny = ny;
  t.cls.assign(e.size(), TerrainClass::kUnknown);
  t.slope_deg.assign(e.size(), nan);
  t.step.assign(e.size(), nan);
  t.roughness.assign(e.size(), nan);
  t.cost.assign(e.size(), nan);

  auto h = [&](int i, int j) -> double {
    if (i < 0 || j < 0 || i >= nx || j >= ny) return std::numeric_limits<double>::quiet_NaN();
    const std::size_t k = e.index(i, j);
    return e.count[k] > 0 ? static_cast<double>(e.height[k]) : std::numeric_limits<double>::quiet_NaN();
  };

  // 1. Local step: the largest height difference to an 8-neighbour.
  std::vector<float> local_step(e.size(), nan);
  for (int j = 0; j < ny; ++j)
    for (int i = 0; i < nx; ++i) {
      const double z = h(i, j);
      if (std::isnan(z)) continue;
      double s = 0.0;
      for (int dj = -1; dj <= 1; ++dj)
        for (int di = -1; di <= 1; ++di) {
          const double zn = h(i + di, j + dj);
          if (!std::isnan(zn)) s = std::max(s, std::abs(zn - z));
        }
      local_step[e.index(i, j)] = static_cast<float>(s);
    }

  // 2. The footprint disc: cell offsets whose centres lie within the radius.
  const double r = params.robot.footprint_radius;
  const int R = static_cast<int>(std::floor(r / c + 1e-9));
  std::vector<std::pair<int, int>> disc;
  auto in_disc = [&](int di, int dj) { return (di * di + dj * dj) * c * c <= r * r + 1e-12; };
  for (int dj = -R; dj <= R; ++dj)
    for (int di = -R; di <= R; ++di)
      if (in_disc(di, dj)) disc.emplace_back(di, dj);

  const double max_slope = params.robot.max_slope_deg;
  const double max_step = params.robot.max_step_height;

  // 3. Unseen drops (file comment). The drop of unknown cell u below the standable
  // known cell at offset (di, dj) from it, or NaN.
  const bool drops = params.unseen_drops && e.ceiling.size() == e.size();
  const double tan_slope = std::tan(max_slope * M_PI / 180.0);
  auto drop_to = [&](int ui, int uj, int di, int dj) -> double {
    const double z = h(ui + di, uj + dj);
    if (std::isnan(z)) return z;
    // A wall's top is no place the robot stands: its own step is beyond the limit.
    if (static_cast<double>(local_step[e.index(ui + di, uj + dj)]) > max_step) return std::numeric_limits<double>::quiet_NaN();
    const double run = std::max(0.0, c * std::sqrt(static_cast<double>(di * di + dj * dj)) - c);
    return z - static_cast<double>(e.ceiling[e.index(ui, uj)]) - run * tan_slope;
  };
  // Per unknown cell under a ceiling, the largest drop to any standable cell within the
  // footprint radius: an upper bound of what a footprint holding it can see, to skip
  // the exact pairs (below) where it is no larger than the step found already.
  std::vector<float> drop_bound(e.size(), nan);
  if (drops)
    for (int j = 0; j < ny; ++j)
      for (int i = 0; i < nx; ++i) {
        const std::size_t u = e.index(i, j);
        if (e.count[u] > 0 || !std::isfinite(e.ceiling[u])) continue;
        double best = 0.0;
        for (const auto& [di, dj] : disc) {
          const double d = drop_to(i, j, di, dj);
          if (d > best) best = d;
        }
        if (best > 0.0) drop_bound[u] = static_cast<float>(best);
      }
  std::vector<std::pair<int, int>> drop_cells;  // offsets from the centre of the footprint's candidates

  const double max_rough = params.effective_roughness_limit();
  const double f = params.risky_fraction;
  const double wsum = params.weight_slope + params.weight_step + params.weight_roughness;
  for (int j = 0; j < ny; ++j)
    for (int i = 0; i < nx; ++i) {
      const std::size_t k = e.index(i, j);
      if (e.count[k] == 0) continue;
      // Plane fit z = a·dx + b·dy + d on the footprint's known cells (offsets in
      // metres from the centre cell, heights relative to it, for conditioning),
      // from the sums of the normal equations; the residual RMS follows from the
      // same sums: Σr² = Σz² − xᵀb for the least-squares solution x.
      const double z0 = h(i, j);
      double sx = 0, sy = 0, sxx = 0, sxy = 0, syy = 0, sz = 0, sxz = 0, syz = 0, szz = 0;
      double step = 0.0;
      std::size_t known = 0;
      for (const auto& [di, dj] : disc) {
        const double z = h(i + di, j + dj);
        if (std::isnan(z)) {
          if (drops && i + di >= 0 && j + dj >= 0 && i + di < nx && j + dj < ny &&
              std::isfinite(drop_bound[e.index(i + di, j + dj)]))
            drop_cells.emplace_back(di, dj);
          continue;
        }
        ++known;
        const double x = di * c, y = dj * c, dz = z - z0;
        sx += x;
        sy += y;
        sxx += x * x;
        sxy += x * y;
        syy += y * y;
        sz += dz;
        sxz += x * dz;
        syz += y * dz;
        szz += dz * dz;
        step = std::max(step, static_cast<double>(local_step[e.index(i + di, j + dj)]));
      }
      if (static_cast<double>(known) < params.min_known_fraction * static_cast<double>(disc.size())) {
        drop_cells.clear();
        continue;
      }
      // Unseen drops between an unknown cell and a standable cell both in this footprint
      // and within a footprint radius of each other.
      bool unseen_drop = false;
      for (const auto& [ui, uj] : drop_cells) {
        if (static_cast<double>(drop_bound[e.index(i + ui, j + uj)]) <= step) continue;
        for (const auto& [di, dj] : disc) {
          if (!in_disc(di - ui, dj - uj)) continue;  // the pair within a footprint radius, as drop_bound's
          const double d = drop_to(i + ui, j + uj, di - ui, dj - uj);
          if (d > step) {
            step = d;
            unseen_drop = true;
          }
        }
      }
      drop_cells.clear();
      t.unseen_drop_cells += unseen_drop && step > f * max_step;
      double slope_deg = 0.0, rough = 0.0;
      if (known >= 3) {
        Eigen::Matrix3d A;
        A << sxx, sxy, sx, sxy, syy, sy, sx, sy, static_cast<double>(known);
        const Eigen::Vector3d bvec(sxz, syz, sz);
        // Collinear cells (one scan line) leave the plane undetermined: no slope, no roughness.
        if (std::abs(A.determinant()) > 1e-12 * std::pow(c, 4)) {
          const Eigen::Vector3d x = A.ldlt().solve(bvec);
          if (x.allFinite()) {
            slope_deg = std::atan(std::hypot(x(0), x(1))) * 180.0 / M_PI;
            rough = std::sqrt(std::max(0.0, szz - x.dot(bvec)) / static_cast<double>(known));
          }
        }
      }
      t.slope_deg[k] = static_cast<float>(slope_deg);
      t.step[k] = static_cast<float>(step);
      t.roughness[k] = static_cast<float>(rough);
      const double qs = slope_deg / max_slope, qh = step / max_step, qr = rough / max_rough;
      const double worst = std::max({qs, qh, qr});
      if (worst > 1.0) {
        t.cls[k] = TerrainClass::kBlocked;
        t.cost[k] = 1.0f;
      } else {
        const bool sparse = static_cast<double>(known) < params.free_known_fraction * static_cast<double>(disc.size());
        t.cls[k] = worst > f || sparse ? TerrainClass::kRisky : TerrainClass::kFree;
        const double cost = (params.weight_slope * qs + params.weight_step * qh + params.weight_roughness * qr) / wsum;
        t.cost[k] = static_cast<float>(std::clamp(cost, 0.0, 1.0));
      }
    }
  return t;
}

}  // namespace rescuemap
