#include "rescuemap/terrain/elevation_map.hpp"

#include <algorithm>
#include <cmath>

#include "rescuemap/core/error.hpp"
#include "rescuemap/core/grid_walk.hpp"
#include "rescuemap/terrain/terrain_schema.hpp"

namespace rescuemap {

namespace {

std::uint64_t key(std::int32_t ix, std::int32_t iy) {
  return (static_cast<std::uint64_t>(static_cast<std::uint32_t>(ix)) << 32) | static_cast<std::uint32_t>(iy);
}

std::int64_t floor_div(std::int64_t a, std::int64_t b) { return a >= 0 ? a / b : -((-a + b - 1) / b); }

// The lattice index of height z at bin width w, clamped so that a wild height
// (a point kilometres up) cannot overflow the 32-bit offset.
std::int64_t lattice(double z, double w) {
  const double q = std::floor(z / w);
  return static_cast<std::int64_t>(std::clamp(q, -1e9, 1e9));
}

// Chan, Golub & LeVeque's pairwise update of (count, mean, M2): b merged into a;
// the histograms and the top and bottom layers merge exactly (lattice bins).
void merge_into(SurfacePatch& a, const SurfacePatch& b) {
  a.histogram.merge(b.histogram);
  a.top.merge(b.top, +1);
  a.bottom.merge(b.bottom, -1);
  const double na = a.count, nb = b.count, n = na + nb;
  const double delta = static_cast<double>(b.mean) - a.mean;
  a.mean = static_cast<float>(a.mean + delta * nb / n);
  a.m2 = static_cast<float>(a.m2 + b.m2 + delta * delta * na * nb / n);
  a.count += b.count;
  a.lo = std::min(a.lo, b.lo);
  a.hi = std::max(a.hi, b.hi);
}

// The sub-bin of the top and bottom layers: a quarter of the surface band (a band of
// 0 keeps the extreme points alone: 10 µm).
double edge_quantum(const ElevationMapParams& p) { return p.surface_band > 0.0 ? 0.25 * p.surface_band : 1e-5; }

// A surface layer holds this many times the points of the layers just above and below
// it (HeightHistogram::densest): a floor under a face's sparse tail, a box top.
constexpr double kPeakRatio = 2.0;

// The finest bin width of the patches' height histograms: a quarter of the surface
// band, so a band-wide layer is found to a quarter of its height while the patch is
// low (16 bins: 16 cm at 4 cm bands), coarser as it grows.
double histogram_base(const ElevationMapParams& p) { return p.surface_band > 0.0 ? 0.25 * p.surface_band : 0.01; }

void erase_patch(ElevationCell& c, int k) {
  for (int m = k; m + 1 < c.used; ++m) c.patches[static_cast<std::size_t>(m)] = c.patches[static_cast<std::size_t>(m) + 1];
  --c.used;
}

}  // namespace

void EdgeLayer::add(float z, double q, int sign) {
  const auto idx = static_cast<std::int32_t>(lattice(z, q));
  if (empty) {
    *this = EdgeLayer{};
    edge = idx;
    empty = false;
  }
  const std::int64_t depth = static_cast<std::int64_t>(sign) * (static_cast<std::int64_t>(edge) - idx);
  if (depth < 0) {  // a new extreme: the layer slides to it
    slide(-depth);
    edge = idx;
  }
  const std::int64_t k = std::max<std::int64_t>(depth, 0);
  if (k >= kSub) return;
  ++count[static_cast<std::size_t>(k)];
  sum[static_cast<std::size_t>(k)] += z;
}

void EdgeLayer::merge(const EdgeLayer& o, int sign) {
  if (o.empty) return;
  if (empty) {
    *this = o;
    return;
  }
  const std::int64_t d = static_cast<std::int64_t>(sign) * (static_cast<std::int64_t>(edge) - o.edge);
  if (d < 0) {  // the other's extreme is beyond ours: slide to it
    slide(-d);
    edge = o.edge;
  }
  const std::int64_t shift = static_cast<std::int64_t>(sign) * (static_cast<std::int64_t>(edge) - o.edge);  // >= 0
  for (int k = 0; k < kSub; ++k) {
    const std::int64_t t = k + shift;
    if (t >= kSub) break;
    count[static_cast<std::size_t>(t)] += o.count[static_cast<std::size_t>(k)];
    sum[static_cast<std::size_t>(t)] += o.sum[static_cast<std::size_t>(k)];
  }
}

void EdgeLayer::slide(std::int64_t m) {
  for (int k = kSub - 1; k >= 0; --k) {
    const bool keep = k - m >= 0;
    count[static_cast<std::size_t>(k)] = keep ? count[static_cast<std::size_t>(k - m)] : 0u;
    sum[static_cast<std::size_t>(k)] = keep ? sum[static_cast<std::size_t>(k - m)] : 0.0f;
  }
}

std::uint32_t EdgeLayer::points() const {
  std::uint32_t n = 0;
  for (std::uint32_t c : count) n += c;
  return n;
}

double EdgeLayer::mean() const {
  double s = 0.0;
  for (float v : sum) s += v;
  const std::uint32_t n = points();
  return n > 0 ? s / n : std::numeric_limits<double>::quiet_NaN();
}

void HeightHistogram::regrid(std::uint8_t new_level, std::int32_t new_offset) {
  std::array<std::uint32_t, kBins> c{};
  std::array<float, kBins> s{};
  const std::int64_t f = std::int64_t{1} << (new_level - level);
  for (int i = 0; i < kBins; ++i) {
    if (count[static_cast<std::size_t>(i)] == 0) continue;
    const std::int64_t j = std::clamp<std::int64_t>(floor_div(offset + i, f) - new_offset, 0, kBins - 1);
    c[static_cast<std::size_t>(j)] += count[static_cast<std::size_t>(i)];
    s[static_cast<std::size_t>(j)] += sum[static_cast<std::size_t>(i)];
  }
  count = c;
  sum = s;
  level = new_level;
  offset = new_offset;
}

void HeightHistogram::occupied(std::uint8_t at_level, std::int64_t& lo, std::int64_t& hi) const {
  int first = 0, last = kBins - 1;
  while (count[static_cast<std::size_t>(first)] == 0) ++first;
  while (count[static_cast<std::size_t>(last)] == 0) --last;
  const std::int64_t f = std::int64_t{1} << (at_level - level);
  lo = floor_div(offset + first, f);
  hi = floor_div(offset + last, f);
}

void HeightHistogram::add(float z, double base) {
  if (total == 0) {
    *this = HeightHistogram{};
    offset = static_cast<std::int32_t>(lattice(z, base));
  } else {
    // The occupied bins and z, on coarser lattices until they span at most kBins.
    std::int64_t lo = 0, hi = 0;
    occupied(level, lo, hi);
    std::uint8_t l = level;
    for (;;) {
      const std::int64_t zi = lattice(z, std::ldexp(base, l));
      const std::int64_t a = std::min(lo, zi), b = std::max(hi, zi);
      if (b - a < kBins || l >= 40) {
        if (l != level || a < offset || b >= offset + kBins) regrid(l, static_cast<std::int32_t>(a));
        break;
      }
      lo = floor_div(lo, 2);
      hi = floor_div(hi, 2);
      ++l;
    }
  }
  const std::int64_t j = std::clamp<std::int64_t>(lattice(z, width(base)) - offset, 0, kBins - 1);
  ++count[static_cast<std::size_t>(j)];
  sum[static_cast<std::size_t>(j)] += z;
  ++total;
}

void HeightHistogram::merge(const HeightHistogram& other) {
  if (other.total == 0) return;
  if (total == 0) {
    *this = other;
    return;
  }
  HeightHistogram b = other;
  const std::uint8_t l0 = std::max(level, b.level);
  std::uint8_t l = l0;
  std::int64_t a = 0, z = 0;
  for (;; ++l) {
    std::int64_t lo1 = 0, hi1 = 0, lo2 = 0, hi2 = 0;
    occupied(l, lo1, hi1);
    b.occupied(l, lo2, hi2);
    a = std::min(lo1, lo2);
    z = std::max(hi1, hi2);
    if (z - a < kBins || l >= 40) break;
  }
  regrid(l, static_cast<std::int32_t>(a));
  b.regrid(l, static_cast<std::int32_t>(a));
  for (int i = 0; i < kBins; ++i) {
    count[static_cast<std::size_t>(i)] += b.count[static_cast<std::size_t>(i)];
    sum[static_cast<std::size_t>(i)] += b.sum[static_cast<std::size_t>(i)];
  }
  total += b.total;
}

HeightHistogram::Layer HeightHistogram::densest(double band, double base, double peak_ratio) const {
  Layer best;
  if (total == 0) return best;
  // One bin more than the band spans: a layer straddles a bin edge as often as not.
  const int n = std::clamp(static_cast<int>(std::lround(band / width(base))), 1, kBins - 1) + 1;
  auto points_in = [&](int first) {  // bins [first, first + n), clipped to the histogram
    std::uint32_t c = 0;
    for (int k = std::max(first, 0); k < std::min(first + n, kBins); ++k) c += count[static_cast<std::size_t>(k)];
    return c;
  };
  for (int i = 0; i + n <= kBins; ++i) {
    const std::uint32_t c = points_in(i);
    if (c == 0 || c < best.count) continue;
    if (peak_ratio > 0.0 &&
        static_cast<double>(c) < peak_ratio * static_cast<double>(std::max(points_in(i - n), points_in(i + n))))
      continue;
    double s = 0.0;
    for (int k = i; k < i + n; ++k) s += sum[static_cast<std::size_t>(k)];
    best.count = c;
    best.mean = s / c;
  }
  return best;
}

void ElevationMapParams::validate() const {
  config::check(elevation_map_schema(), *this, "elevation.");  // every range (terrain_schema.hpp)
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
  g.ceiling.assign(g.size(), nan);
  return g;
}

ElevationMap::ElevationMap(ElevationMapParams params) : params_(params) { params_.validate(); }

void ElevationMap::add_point(ElevationCell& c, float z, bool surface_return) {
  const float gap = static_cast<float>(params_.overhang_gap);
  const double base = histogram_base(params_);
  const double q = edge_quantum(params_);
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
      merge_into(c.patches[static_cast<std::size_t>(best)], c.patches[static_cast<std::size_t>(best) + 1]);
      erase_patch(c, best + 1);
    }
  }
  if (k < 0) {  // a new patch
    int at = 0;
    while (at < c.used && c.patches[static_cast<std::size_t>(at)].lo < z) ++at;
    if (c.patches.size() < static_cast<std::size_t>(c.used) + 1) c.patches.resize(static_cast<std::size_t>(c.used) + 1);
    for (int m = c.used; m > at; --m) c.patches[static_cast<std::size_t>(m)] = c.patches[static_cast<std::size_t>(m) - 1];
    SurfacePatch p;
    p.lo = p.hi = p.mean = z;
    p.count = 1;
    p.top.add(z, q, +1);
    p.bottom.add(z, q, -1);
    if (surface_return) p.histogram.add(z, base);
    c.patches[static_cast<std::size_t>(at)] = p;
    ++c.used;
    return;
  }
  SurfacePatch& p = c.patches[static_cast<std::size_t>(k)];
  if (surface_return) p.histogram.add(z, base);
  // Welford's update of mean and M2.
  ++p.count;
  const float d = z - p.mean;
  p.mean += d / static_cast<float>(p.count);
  p.m2 += d * (z - p.mean);
  p.top.add(z, q, +1);
  p.bottom.add(z, q, -1);
  p.lo = std::min(p.lo, z);
  p.hi = std::max(p.hi, z);
  // Merge neighbours the grown interval now reaches.
  while (k + 1 < c.used && c.patches[static_cast<std::size_t>(k) + 1].lo - c.patches[static_cast<std::size_t>(k)].hi < gap) {
    merge_into(c.patches[static_cast<std::size_t>(k)], c.patches[static_cast<std::size_t>(k) + 1]);
    erase_patch(c, k + 1);
  }
  while (k > 0 && c.patches[static_cast<std::size_t>(k)].lo - c.patches[static_cast<std::size_t>(k) - 1].hi < gap) {
    merge_into(c.patches[static_cast<std::size_t>(k) - 1], c.patches[static_cast<std::size_t>(k)]);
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
  const double sin_incidence = std::sin(params_.surface_min_incidence_deg * M_PI / 180.0);
  const bool carve = origin_ok && params_.ceiling_walk > 0.0;
  CeilingCursor cursor;
  for (const Point3f& pf : points) {
    const Eigen::Vector3d p = pf.cast<double>();
    if (!within_extent(p)) {
      ++st.skipped;
      continue;
    }
    bool surface_return = true;
    if (origin_ok) {
      const double r2 = (p - origin).squaredNorm();
      if (r2 < r2_min || r2 > r2_max || p.z() > z_max) {
        ++st.skipped;
        continue;
      }
      surface_return = origin.z() - p.z() >= sin_incidence * std::sqrt(r2);
      st.came_down += surface_return;
    }
    const auto ix = static_cast<std::int32_t>(std::floor(p.x() * inv));
    const auto iy = static_cast<std::int32_t>(std::floor(p.y() * inv));
    ElevationCell& cell = cells_[key(ix, iy)];
    if (cell.filled) cell = ElevationCell{};  // measured ground replaces inferred ground
    add_point(cell, pf.z(), surface_return);
    if (carve && p.z() < origin.z()) carve_ceiling(origin, p, cursor);
    grow_bounds(ix, iy);
    ++st.inserted;
  }
  return st;
}

InsertStats ElevationMap::insert(std::span<const Point3f> points) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  return insert(points, Eigen::Vector3d(nan, nan, nan));
}

bool ElevationMap::within_extent(const Eigen::Vector3d& p) const {
  return p.allFinite() && std::abs(p.x()) <= params_.max_extent && std::abs(p.y()) <= params_.max_extent;
}

void ElevationMap::grow_bounds(std::int32_t ix, std::int32_t iy) {
  ix_min_ = std::min(ix_min_, ix);
  ix_max_ = std::max(ix_max_, ix);
  iy_min_ = std::min(iy_min_, iy);
  iy_max_ = std::max(iy_max_, iy);
}

void ElevationMap::carve_ceiling(const Eigen::Vector3d& o, const Eigen::Vector3d& p, CeilingCursor& cur) {
  const Eigen::Vector3d d = p - o;
  const double len = d.norm(), horizontal = d.head<2>().norm();
  // A vertical beam passes over its own cell only, where its return is.
  if (!(len > params_.ceiling_margin) || !(horizontal > 0.0)) return;
  const double t1 = 1.0 - params_.ceiling_margin / len;
  const double t0 = std::max(0.0, 1.0 - params_.ceiling_walk / horizontal);
  if (!(t0 < t1)) return;
  const Eigen::Vector2d a = (o + t0 * d).head<2>(), b = (o + t1 * d).head<2>();
  const double inv = 1.0 / params_.cell_size;
  walk_grid<2>(a, b, inv, [&](const std::array<std::int64_t, 2>& c, double s_in, double s_out) {
    // The beam's height where it crosses the middle of its track over the cell: on a
    // 5 cm cell of a 25° slope the surface varies by 1 cm along it, far below a step.
    const double t = t0 + (t1 - t0) * 0.5 * (s_in + s_out);
    const auto z = static_cast<float>(o.z() + t * d.z());
    const std::int64_t tx = floor_div(c[0], kCeilingTile), ty = floor_div(c[1], kCeilingTile);
    const std::uint64_t k = key(static_cast<std::int32_t>(tx), static_cast<std::int32_t>(ty));
    if (cur.tile == nullptr || k != cur.key) {
      auto [it, fresh] = ceilings_.try_emplace(k);
      if (fresh) it->second.z.fill(std::numeric_limits<float>::infinity());
      cur.key = k;
      cur.tile = &it->second;  // node-based map: stable across rehashes
    }
    float& slot = cur.tile->z[static_cast<std::size_t>((c[1] - ty * kCeilingTile) * kCeilingTile + (c[0] - tx * kCeilingTile))];
    slot = std::min(slot, z);
  });
}

float ElevationMap::ceiling_cell(std::int64_t ix, std::int64_t iy) const {
  const std::int64_t tx = floor_div(ix, kCeilingTile), ty = floor_div(iy, kCeilingTile);
  const auto it = ceilings_.find(key(static_cast<std::int32_t>(tx), static_cast<std::int32_t>(ty)));
  if (it == ceilings_.end()) return std::numeric_limits<float>::quiet_NaN();
  const float z = it->second.z[static_cast<std::size_t>((iy - ty * kCeilingTile) * kCeilingTile + (ix - tx * kCeilingTile))];
  return std::isfinite(z) ? z : std::numeric_limits<float>::quiet_NaN();
}

double ElevationMap::ceiling_at(double x, double y) const {
  const std::optional<std::array<std::int32_t, 2>> c = cell_index(x, y);
  return c ? ceiling_cell((*c)[0], (*c)[1]) : std::numeric_limits<double>::quiet_NaN();
}

std::optional<std::array<std::int32_t, 2>> ElevationMap::cell_index(double x, double y) const {
  if (!std::isfinite(x) || !std::isfinite(y) || std::abs(x) > params_.max_extent || std::abs(y) > params_.max_extent)
    return std::nullopt;
  const double inv = 1.0 / params_.cell_size;
  return std::array<std::int32_t, 2>{static_cast<std::int32_t>(std::floor(x * inv)),
                                     static_cast<std::int32_t>(std::floor(y * inv))};
}

InsertStats ElevationMap::insert_fill(std::span<const Point3f> points) {
  InsertStats st;
  const double inv = 1.0 / params_.cell_size;
  for (const Point3f& pf : points) {
    const Eigen::Vector3d p = pf.cast<double>();
    if (!within_extent(p)) {
      ++st.skipped;
      continue;
    }
    const auto ix = static_cast<std::int32_t>(std::floor(p.x() * inv));
    const auto iy = static_cast<std::int32_t>(std::floor(p.y() * inv));
    auto [it, fresh] = cells_.try_emplace(key(ix, iy));
    if (!fresh && !it->second.filled) {  // a scan saw it
      ++st.skipped;
      continue;
    }
    it->second.filled = true;
    add_point(it->second, pf.z(), true);
    grow_bounds(ix, iy);
    ++st.inserted;
  }
  return st;
}

const ElevationCell* ElevationMap::cell_at(double x, double y) const {
  const std::optional<std::array<std::int32_t, 2>> c = cell_index(x, y);
  if (!c) return nullptr;
  auto it = cells_.find(key((*c)[0], (*c)[1]));
  return it == cells_.end() ? nullptr : &it->second;
}

template <typename F>
void ElevationMap::for_each_neighbour(std::int32_t ix, std::int32_t iy, F&& f) const {
  for (int dj = -1; dj <= 1; ++dj)
    for (int di = -1; di <= 1; ++di) {
      if (di == 0 && dj == 0) continue;
      const auto it = cells_.find(key(ix + di, iy + dj));
      if (it != cells_.end() && it->second.used > 0) f(it->second.ground());
    }
}

double ElevationMap::surface_height(std::int32_t ix, std::int32_t iy) const {
  const SurfacePatch& p = cells_.at(key(ix, iy)).ground();
  const auto min_pts = static_cast<std::uint32_t>(params_.min_top_points);
  // The densest band-wide layer of the patch (any), and the densest that is a peak of
  // its height profile: a surface under whatever lies above it.
  const double base = histogram_base(params_);
  const HeightHistogram::Layer any = p.histogram.densest(params_.surface_band, base);
  const HeightHistogram::Layer dense = p.histogram.densest(params_.surface_band, base, kPeakRatio);
  // No layer of min_top_points: no surface was seen here. When the points all lie above
  // the floor of a neighbour holding leak_ratio times as many points above that floor,
  // they are the tail of its face (range noise) and say nothing of this cell's ground:
  // unknown (NaN), not the height of a face that is not here. Unless a neighbour's top
  // layer of min_top_points reaches their height: then they are the sparse edge of the
  // top that stands there (a box against a wall), an obstacle to keep.
  if (any.count < min_pts) {
    bool tail = false, supported = false;
    const double h = p.height(), band = params_.surface_band;
    for_each_neighbour(ix, iy, [&](const SurfacePatch& q) {
      if (static_cast<double>(q.raised_points()) >= params_.leak_ratio * static_cast<double>(p.count) &&
          static_cast<double>(p.lo) > q.base_height() + band)
        tail = true;
      if (q.top_count() >= min_pts && h >= q.height() - band && h <= static_cast<double>(q.hi) + band)
        supported = true;
    });
    if (tail && !supported) return std::numeric_limits<double>::quiet_NaN();
  }
  // A top of fewer than min_top_points over a peak layer that holds at least that many
  // and min_layer_share of the patch: the few points above are stray returns (mixed
  // pixels, grazing-angle noise) or a face's stray tail, and the layer stands, in a cell
  // of any size. (A face in the cell has no peak: a wall is densest at the sensor's
  // height, where the scanner's near-horizontal beams meet it, but evenly so.)
  if (p.top_count() < min_pts && dense.count >= min_pts &&
      static_cast<double>(dense.count) >= params_.min_layer_share * static_cast<double>(p.count))
    return dense.mean;
  // Other cells with few points keep their top layer: there is no majority to outvote it.
  if (p.count < 4u * min_pts) return p.height();
  const double n = static_cast<double>(p.count), share = params_.min_layer_share;
  // The top layer is the surface when it holds enough of the patch's points, and
  // whenever no layer below does (then the points are spread over the height of a
  // face in the cell: a wall, a box side, an obstacle as high as its top).
  if (p.top_count() >= min_pts && static_cast<double>(p.top_count()) >= share * n) return p.height();
  if (dense.count < min_pts || static_cast<double>(dense.count) < share * n) return p.height();
  // A thin top over a well-populated layer: the points above it are either a face in
  // this cell or the tail of a face next door: range noise (1 cm, 1 % beyond 1 m)
  // strews a wall's returns 5-10 cm into the lane, thinning out away from the face. A
  // neighbour holding leak_ratio times as many points above its floor holds the face:
  // here the dense layer stands (the floor, or a box top against that wall). A face on
  // the edge between two cells leaves both about equal: both keep their top, as the
  // face belongs to both.
  const double own = p.raised_points();
  bool leak = false;
  for_each_neighbour(ix, iy, [&](const SurfacePatch& q) {
    leak = leak || static_cast<double>(q.raised_points()) >= params_.leak_ratio * own;
  });
  if (leak) return dense.mean;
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
      // One index for the cell, its ceiling and its surface rule (x · (1/c), not x / c:
      // they can round apart on a cell edge).
      const std::optional<std::array<std::int32_t, 2>> idx = cell_index(ctr.x(), ctr.y());
      if (!idx) continue;
      const auto [ix, iy] = *idx;
      const std::size_t k = g.index(i, j);
      if (!ceilings_.empty()) g.ceiling[k] = ceiling_cell(ix, iy);
      const auto it = cells_.find(key(ix, iy));
      if (it == cells_.end() || it->second.used == 0) continue;
      const ElevationCell* cell = &it->second;
      const SurfacePatch& p = cell->ground();
      const double h = surface_height(ix, iy);
      if (!std::isfinite(h)) continue;  // only a neighbour's face tail fell here: unknown
      g.height[k] = static_cast<float>(h);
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
