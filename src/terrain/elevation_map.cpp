#include "rescuemap/terrain/elevation_map.hpp"

#include <algorithm>
#include <cmath>

#include "rescuemap/core/error.hpp"

namespace rescuemap {

namespace {

std::uint64_t key(std::int32_t ix, std::int32_t iy) {
  return (static_cast<std::uint64_t>(static_cast<std::uint32_t>(ix)) << 32) | static_cast<std::uint32_t>(iy);
}

// Chan, Golub & LeVeque's pairwise update of (count, mean, M2): b merged into a.
void merge_into(SurfacePatch& a, const SurfacePatch& b, float band) {
  const double na = a.count, nb = b.count, n = na + nb;
  const double delta = static_cast<double>(b.mean) - a.mean;
  a.mean = static_cast<float>(a.mean + delta * nb / n);
  a.m2 = static_cast<float>(a.m2 + b.m2 + delta * delta * na * nb / n);
  a.count += b.count;
  // The top layer belongs to the higher patch; the other one's top joins it
  // when it reaches into the band.
  if (b.hi > a.hi) {
    const bool keep = a.hi >= b.hi - band;
    const float s = keep ? a.top_sum : 0.0f;
    const std::uint32_t c = keep ? a.top_count : 0;
    a.top_sum = b.top_sum + s;
    a.top_count = b.top_count + c;
  } else if (b.hi >= a.hi - band) {
    a.top_sum += b.top_sum;
    a.top_count += b.top_count;
  }
  // The bottom layer, mirrored: it belongs to the lower patch.
  if (b.lo < a.lo) {
    const bool keep = a.lo <= b.lo + band;
    a.base_sum = b.base_sum + (keep ? a.base_sum : 0.0f);
    a.base_count = b.base_count + (keep ? a.base_count : 0);
  } else if (b.lo <= a.lo + band) {
    a.base_sum += b.base_sum;
    a.base_count += b.base_count;
  }
  a.lo = std::min(a.lo, b.lo);
  a.hi = std::max(a.hi, b.hi);
}

void erase_patch(ElevationCell& c, int k) {
  for (int m = k; m + 1 < c.used; ++m) c.patches[static_cast<std::size_t>(m)] = c.patches[static_cast<std::size_t>(m) + 1];
  --c.used;
}

}  // namespace

void ElevationMapParams::validate() const {
  require_in_range("elevation.cell_size", cell_size, 0.005, 10.0);
  require_in_range("elevation.overhang_gap", overhang_gap, 0.02, 20.0);
  require_in_range("elevation.surface_band", surface_band, 0.0, 5.0);
  require_in_range("elevation.min_range", min_range, 0.0, 1000.0);
  require_in_range("elevation.max_range", max_range, 0.0, 1e5);
  require_in_range("elevation.max_above_sensor", max_above_sensor, 0.0, 1000.0);
  require_in_range("elevation.max_patches", max_patches, 1, 4);
  require_in_range("elevation.min_top_points", min_top_points, 1, 1000);
  require_in_range("elevation.min_layer_share", min_layer_share, 0.0, 1.0);
  require_in_range("elevation.leak_ratio", leak_ratio, 1.0, 1000.0);
  require_in_range("elevation.max_extent", max_extent, 1.0, 1e6);
  if (max_extent / cell_size > 1e9)
    throw InvalidArgument("elevation.max_extent / elevation.cell_size must stay below 1e9 cells");
}

std::size_t ElevationGrid::known_cells() const {
  return static_cast<std::size_t>(std::count_if(count.begin(), count.end(), [](std::uint32_t c) { return c > 0; }));
}

ElevationGrid ElevationGrid::unknown(double cell_size, double x0, double y0, int nx, int ny) {
  if (nx < 1 || ny < 1 || static_cast<double>(nx) * ny > 4e8)
    throw InvalidArgument("elevation grid: nx, ny must be >= 1 and nx·ny <= 4e8");
  ElevationGrid g;
  g.cell_size = cell_size;
  g.x0 = x0;
  g.y0 = y0;
  g.nx = nx;
  g.ny = ny;
  const float nan = std::numeric_limits<float>::quiet_NaN();
  g.height.assign(g.size(), nan);
  g.min.assign(g.size(), nan);
  g.max.assign(g.size(), nan);
  g.mean.assign(g.size(), nan);
  g.variance.assign(g.size(), nan);
  g.count.assign(g.size(), 0);
  g.levels.assign(g.size(), 0);
  return g;
}

ElevationMap::ElevationMap(ElevationMapParams params) : params_(params) { params_.validate(); }

void ElevationMap::add_point(ElevationCell& c, float z) {
  const float gap = static_cast<float>(params_.overhang_gap);
  const float band = static_cast<float>(params_.surface_band);
  // The patch z belongs to: within `gap` of its interval (then neighbours that
  // it now bridges merge with it, Triebel et al. 2006 §III).
  int k = -1;
  for (int m = 0; m < c.used; ++m) {
    const SurfacePatch& p = c.patches[static_cast<std::size_t>(m)];
    if (z >= p.lo - gap && z <= p.hi + gap) {
      k = m;
      break;
    }
  }
  if (k < 0 && c.used == params_.max_patches) {
    // Full: of the gaps between neighbours, the new point's included, the
    // smallest closes. Either the point joins its nearer neighbour patch, or
    // the two existing patches nearest each other merge and the point starts one.
    int at = 0;
    while (at < c.used && c.patches[static_cast<std::size_t>(at)].lo < z) ++at;
    const float below = at > 0 ? z - c.patches[static_cast<std::size_t>(at) - 1].hi : std::numeric_limits<float>::infinity();
    const float above = at < c.used ? c.patches[static_cast<std::size_t>(at)].lo - z : std::numeric_limits<float>::infinity();
    int best = -1;
    float best_gap = std::numeric_limits<float>::infinity();
    for (int m = 0; m + 1 < c.used; ++m) {
      const float g = c.patches[static_cast<std::size_t>(m) + 1].lo - c.patches[static_cast<std::size_t>(m)].hi;
      if (g < best_gap) {
        best_gap = g;
        best = m;
      }
    }
    if (std::min(below, above) <= best_gap) {
      k = below <= above ? at - 1 : at;
    } else {
      merge_into(c.patches[static_cast<std::size_t>(best)], c.patches[static_cast<std::size_t>(best) + 1], band);
      erase_patch(c, best + 1);
    }
  }
  if (k < 0) {  // a new patch
    int at = 0;
    while (at < c.used && c.patches[static_cast<std::size_t>(at)].lo < z) ++at;
    for (int m = c.used; m > at; --m) c.patches[static_cast<std::size_t>(m)] = c.patches[static_cast<std::size_t>(m) - 1];
    SurfacePatch p;
    p.lo = p.hi = p.mean = z;
    p.count = 1;
    p.top_sum = p.base_sum = z;
    p.top_count = p.base_count = 1;
    c.patches[static_cast<std::size_t>(at)] = p;
    ++c.used;
    return;
  }
  SurfacePatch& p = c.patches[static_cast<std::size_t>(k)];
  // Welford's update of mean and M2.
  ++p.count;
  const float d = z - p.mean;
  p.mean += d / static_cast<float>(p.count);
  p.m2 += d * (z - p.mean);
  // The top layer: a new highest point more than `band` above the old top starts
  // a new layer (no old point can be in it); otherwise it joins the layer when
  // within `band` of the top. Points that drop out of the band as the top rises
  // by less than `band` stay counted: the height errs by at most `band`.
  if (z > p.hi + band) {
    p.top_sum = z;
    p.top_count = 1;
  } else if (z >= std::max(p.hi, z) - band) {
    p.top_sum += z;
    ++p.top_count;
  }
  // The bottom layer, mirrored (the floor under stray returns, ElevationMap::grid).
  if (z < p.lo - band) {
    p.base_sum = z;
    p.base_count = 1;
  } else if (z <= std::min(p.lo, z) + band) {
    p.base_sum += z;
    ++p.base_count;
  }
  p.lo = std::min(p.lo, z);
  p.hi = std::max(p.hi, z);
  // Merge neighbours the grown interval now reaches.
  while (k + 1 < c.used && c.patches[static_cast<std::size_t>(k) + 1].lo - c.patches[static_cast<std::size_t>(k)].hi < gap) {
    merge_into(c.patches[static_cast<std::size_t>(k)], c.patches[static_cast<std::size_t>(k) + 1], band);
    erase_patch(c, k + 1);
  }
  while (k > 0 && c.patches[static_cast<std::size_t>(k)].lo - c.patches[static_cast<std::size_t>(k) - 1].hi < gap) {
    merge_into(c.patches[static_cast<std::size_t>(k) - 1], c.patches[static_cast<std::size_t>(k)], band);
    erase_patch(c, k);
    --k;
  }
}

InsertStats ElevationMap::insert(std::span<const Point3f> points, const Eigen::Vector3d& origin) {
  InsertStats st;
  const double inv = 1.0 / params_.cell_size;
  const double r2_min = params_.min_range * params_.min_range;
  const double r2_max = params_.max_range > 0.0 ? params_.max_range * params_.max_range : std::numeric_limits<double>::infinity();
  const double z_max = params_.max_above_sensor > 0.0 ? origin.z() + params_.max_above_sensor : std::numeric_limits<double>::infinity();
  const bool origin_ok = origin.allFinite();
  for (const Point3f& pf : points) {
    const Eigen::Vector3d p = pf.cast<double>();
    if (!p.allFinite() || std::abs(p.x()) > params_.max_extent || std::abs(p.y()) > params_.max_extent) {
      ++st.skipped;
      continue;
    }
    if (origin_ok) {
      const double r2 = (p - origin).squaredNorm();
      if (r2 < r2_min || r2 > r2_max || p.z() > z_max) {
        ++st.skipped;
        continue;
      }
    }
    const auto ix = static_cast<std::int32_t>(std::floor(p.x() * inv));
    const auto iy = static_cast<std::int32_t>(std::floor(p.y() * inv));
    add_point(cells_[key(ix, iy)], pf.z());
    ix_min_ = std::min(ix_min_, ix);
    ix_max_ = std::max(ix_max_, ix);
    iy_min_ = std::min(iy_min_, iy);
    iy_max_ = std::max(iy_max_, iy);
    ++st.inserted;
  }
  return st;
}

InsertStats ElevationMap::insert(std::span<const Point3f> points) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  return insert(points, Eigen::Vector3d(nan, nan, nan));
}

const ElevationCell* ElevationMap::cell_at(double x, double y) const {
  const double inv = 1.0 / params_.cell_size;
  if (!std::isfinite(x) || !std::isfinite(y) || std::abs(x) > params_.max_extent || std::abs(y) > params_.max_extent)
    return nullptr;
  auto it = cells_.find(key(static_cast<std::int32_t>(std::floor(x * inv)), static_cast<std::int32_t>(std::floor(y * inv))));
  return it == cells_.end() ? nullptr : &it->second;
}

std::uint32_t ElevationMap::elevated_points(std::int32_t ix, std::int32_t iy) const {
  const auto it = cells_.find(key(ix, iy));
  if (it == cells_.end() || it->second.used == 0) return 0;
  const SurfacePatch& p = it->second.ground();
  return p.count - std::min(p.count, p.base_count);
}

double ElevationMap::surface_height(std::int32_t ix, std::int32_t iy) const {
  const SurfacePatch& p = cells_.at(key(ix, iy)).ground();
  const auto min_pts = static_cast<std::uint32_t>(params_.min_top_points);
  // Cells with few points keep their top layer: there is no majority to outvote it.
  if (p.count < 4u * min_pts) return p.height();
  const double n = static_cast<double>(p.count), share = params_.min_layer_share;
  // The top layer is the surface when it holds enough of the patch's points, and
  // whenever the bottom layer does not (then the points are spread over the height
  // of a face in the cell: a wall, a box side, an obstacle as high as its top).
  if (p.top_count >= min_pts && static_cast<double>(p.top_count) >= share * n) return p.height();
  if (p.base_count < min_pts || static_cast<double>(p.base_count) < share * n) return p.height();
  // A thin top over a well-populated bottom layer. A top of fewer than min_top_points
  // is stray returns (mixed pixels, grazing-angle noise): the floor below stands.
  if (p.top_count < min_pts) return p.base_height();
  // Otherwise the points above the floor are either a face in this cell or the tail
  // of a face next door: range noise (1 cm, 1 % beyond 1 m) strews a wall's returns
  // 5-10 cm into the lane, thinning out away from the face. A neighbour holding
  // leak_ratio times as many points above its floor holds the face: here the floor
  // stands. A face on the edge between two cells leaves both about equal: both keep
  // their top, as the face belongs to both.
  const std::uint32_t own = p.count - std::min(p.count, p.base_count);
  for (int dj = -1; dj <= 1; ++dj)
    for (int di = -1; di <= 1; ++di)
      if ((di != 0 || dj != 0) &&
          static_cast<double>(elevated_points(ix + di, iy + dj)) >= params_.leak_ratio * static_cast<double>(own))
        return p.base_height();
  return p.height();
}

ElevationGrid ElevationMap::grid(int pad) const {
  const double c = params_.cell_size;
  if (cells_.empty()) return ElevationGrid::unknown(c, 0.0, 0.0, 1, 1);
  if (pad < 0 || pad > 100000) throw InvalidArgument("elevation grid: pad must be in [0, 100000]");
  const double x0 = (static_cast<double>(ix_min_) - pad) * c, y0 = (static_cast<double>(iy_min_) - pad) * c;
  const double nx = static_cast<double>(ix_max_) - ix_min_ + 1 + 2.0 * pad;
  const double ny = static_cast<double>(iy_max_) - iy_min_ + 1 + 2.0 * pad;
  if (nx * ny > 4e8) throw InvalidArgument("elevation grid: the map spans more than 4e8 cells; use a larger cell_size");
  return grid(x0, y0, static_cast<int>(nx), static_cast<int>(ny));
}

ElevationGrid ElevationMap::grid(double x0, double y0, int nx, int ny) const {
  const double c = params_.cell_size;
  ElevationGrid g = ElevationGrid::unknown(c, x0, y0, nx, ny);
  for (int j = 0; j < ny; ++j)
    for (int i = 0; i < nx; ++i) {
      const Eigen::Vector2d ctr = g.center(i, j);
      const ElevationCell* cell = cell_at(ctr.x(), ctr.y());
      if (cell == nullptr || cell->used == 0) continue;
      // The cell's index exactly as cell_at() computed it (x · (1/c), not x / c: they
      // can round apart on a cell edge).
      const double inv = 1.0 / c;
      const auto ix = static_cast<std::int32_t>(std::floor(ctr.x() * inv));
      const auto iy = static_cast<std::int32_t>(std::floor(ctr.y() * inv));
      const SurfacePatch& p = cell->ground();
      const std::size_t k = g.index(i, j);
      g.height[k] = static_cast<float>(surface_height(ix, iy));
      g.min[k] = p.lo;
      g.max[k] = p.hi;
      g.mean[k] = p.mean;
      g.variance[k] = static_cast<float>(p.variance());
      g.count[k] = p.count;
      g.levels[k] = cell->used;
    }
  return g;
}

}  // namespace rescuemap
