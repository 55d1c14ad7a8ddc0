#include "rescuemap/sim/arena.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "rescuemap/core/error.hpp"
#include "rescuemap/sensor/rng.hpp"
#include "rescuemap/core/units.hpp"
#include "rescuemap/sim/simulation_schema.hpp"

namespace rescuemap {

namespace {


Eigen::Vector3f v3(double x, double y, double z) {
  return Eigen::Vector3f(static_cast<float>(x), static_cast<float>(y), static_cast<float>(z));
}

// A vertical wall face that clutter and fiducials can stand against.
struct Face {
  int axis;      // 0: the face is a plane x = c, 1: y = c
  double c;      // plane coordinate
  double sign;   // +1 / -1: direction of the lane side (box grows that way)
  double lo, hi; // extent along the other horizontal axis
};

struct Rect {
  Eigen::Vector2d lo, hi;
  bool overlaps(const Rect& o, double margin) const {
    return lo.x() < o.hi.x() + margin && o.lo.x() < hi.x() + margin && lo.y() < o.hi.y() + margin &&
           o.lo.y() < hi.y() + margin;
  }
};

// The box of size (along, depth) standing against `f` at position u along it.
Rect box_at_face(const Face& f, double u, double along, double depth) {
  const double d0 = f.sign > 0 ? f.c : f.c - depth;
  const double d1 = f.sign > 0 ? f.c + depth : f.c;
  Rect r;
  if (f.axis == 0) {
    r.lo = {d0, u};
    r.hi = {d1, u + along};
  } else {
    r.lo = {u, d0};
    r.hi = {u + along, d1};
  }
  return r;
}

}  // namespace

void ArenaParams::validate() const {
  config::check(arena_schema(), *this, "arena.");  // the ranges (simulation_schema.hpp)
  // Cross-field rules: the features need room in the lanes and blocks.
  if (pit_and_step && (path_width < 1.0 || block_width < 2.0))
    throw InvalidArgument("arena: pit_and_step needs path_width >= 1 m and block_width >= 2 m");
  if (ridge_ramps && middle_length() < 4.0 * ramp_length + 1.0)
    throw InvalidArgument("arena: ridge_ramps need middle_length (2 block_length + stepfield_length) >= "
                          "4 ramp_length + 1 m");
  if (sideways_ramps && middle_length() < 2.0 * ramp_length + 1.0)
    throw InvalidArgument("arena: sideways_ramps need middle_length >= 2 ramp_length + 1 m");
  if (steep_ramps && block_width < 1.6)
    throw InvalidArgument("arena: steep_ramps need block_width >= 1.6 m");
}

double Arena::cast(const Eigen::Vector3d& origin, const Eigen::Vector3d& dir, double t_max) const {
  const RayHit h = bvh.intersect(origin.cast<float>(), dir.cast<float>(), static_cast<float>(t_max));
  return h.hit() ? static_cast<double>(h.t) : std::numeric_limits<double>::infinity();
}

double Arena::ground_height(double x, double y, double z_from) const {
  const double t = cast(Eigen::Vector3d(x, y, z_from), Eigen::Vector3d(0, 0, -1), z_from + 10.0);
  return std::isfinite(t) ? z_from - t : -std::numeric_limits<double>::infinity();
}

bool Arena::in_rough_zone(const Eigen::Vector2d& p) const {
  return std::any_of(rough.begin(), rough.end(), [&](const RoughZone& z) { return z.contains(p); });
}

Arena build_arena(const ArenaParams& params, std::uint64_t seed) {
  params.validate();
  Arena a;
  a.params = params;
  TriangleMesh& m = a.mesh;
  const double pw = params.path_width, W = params.block_width, L = params.middle_length();
  const double h = params.wall_height, wt = params.wall_thickness;
  const double bl = params.block_length, sl = params.stepfield_length;
  Rng rng = Rng::derived(seed, 0xA7E4A);
  // West lane terrain elements (pit_and_step): the pit against the outer wall,
  // clear of the robot's wheels on the lane centre line; the step across the lane.
  const RoughZone pit{{-pw, 0.35 * W - 0.3}, {-pw + 0.25, 0.35 * W + 0.3}};
  const RoughZone step{{-pw, 0.7 * W - 0.3}, {0.0, 0.7 * W + 0.3}};

  // Floor, in tiles of about 1.2 m so the BVH can separate it.
  {
    const double x0 = -pw - wt, x1 = L + pw + wt, y0 = -pw - wt, y1 = W + pw + wt;
    const int nx = std::max(1, static_cast<int>(std::ceil((x1 - x0) / 1.2)));
    const int ny = std::max(1, static_cast<int>(std::ceil((y1 - y0) / 1.2)));
    for (int i = 0; i < nx; ++i)
      for (int j = 0; j < ny; ++j) {
        const double xa = x0 + (x1 - x0) * i / nx, xb = x0 + (x1 - x0) * (i + 1) / nx;
        const double ya = y0 + (y1 - y0) * j / ny, yb = y0 + (y1 - y0) * (j + 1) / ny;
        if (!params.pit_and_step) {
          m.add_quad(v3(xa, ya, 0), v3(xb, ya, 0), v3(xb, yb, 0), v3(xa, yb, 0), Surface::kFloor);
          continue;
        }
        // The tile around the pit's hole: up to four rectangles.
        const double px0 = std::clamp(pit.lo.x(), xa, xb), px1 = std::clamp(pit.hi.x(), xa, xb);
        const double py0 = std::clamp(pit.lo.y(), ya, yb), py1 = std::clamp(pit.hi.y(), ya, yb);
        auto rect = [&](double a0, double a1, double b0, double b1) {
          if (a1 - a0 > 1e-9 && b1 - b0 > 1e-9)
            m.add_quad(v3(a0, b0, 0), v3(a1, b0, 0), v3(a1, b1, 0), v3(a0, b1, 0), Surface::kFloor);
        };
        if (px1 - px0 <= 1e-9 || py1 - py0 <= 1e-9) {
          rect(xa, xb, ya, yb);
        } else {
          rect(xa, px0, ya, yb);
          rect(px1, xb, ya, yb);
          rect(px0, px1, ya, py0);
          rect(px0, px1, py1, yb);
        }
      }
  }
  if (params.pit_and_step) {
    // The pit: bottom and four walls below the floor (RoboCup Rescue "holes").
    const double d = params.pit_depth;
    const double x0 = pit.lo.x(), x1 = pit.hi.x(), y0 = pit.lo.y(), y1 = pit.hi.y();
    m.add_quad(v3(x0, y0, -d), v3(x1, y0, -d), v3(x1, y1, -d), v3(x0, y1, -d), Surface::kFloor);
    m.add_quad(v3(x0, y0, -d), v3(x1, y0, -d), v3(x1, y0, 0), v3(x0, y0, 0), Surface::kFloor);
    m.add_quad(v3(x0, y1, -d), v3(x1, y1, -d), v3(x1, y1, 0), v3(x0, y1, 0), Surface::kFloor);
    m.add_quad(v3(x0, y0, -d), v3(x0, y1, -d), v3(x0, y1, 0), v3(x0, y0, 0), Surface::kFloor);
    m.add_quad(v3(x1, y0, -d), v3(x1, y1, -d), v3(x1, y1, 0), v3(x1, y0, 0), Surface::kFloor);
    a.rough.push_back(RoughZone{pit.lo, pit.hi});
    // The stair step: a platform across the lane, climbed up and down.
    m.add_box(v3(step.lo.x(), step.lo.y(), 0), v3(step.hi.x(), step.hi.y(), params.stair_step_height), Surface::kStairs);
    a.rough.push_back(RoughZone{step.lo, step.hi});
  }
  // Outer walls.
  m.add_box(v3(-pw - wt, -pw - wt, 0), v3(L + pw + wt, -pw, h), Surface::kWall);
  m.add_box(v3(-pw - wt, W + pw, 0), v3(L + pw + wt, W + pw + wt, h), Surface::kWall);
  m.add_box(v3(-pw - wt, -pw, 0), v3(-pw, W + pw, h), Surface::kWall);
  m.add_box(v3(L + pw, -pw, 0), v3(L + pw + wt, W + pw, h), Surface::kWall);
  // The two closed blocks.
  m.add_box(v3(0, 0, 0), v3(bl, W, h), Surface::kBlock);
  m.add_box(v3(bl + sl, 0, 0), v3(L, W, h), Surface::kBlock);

  // Stepfield (posts of seeded heights) or stairs up to the east block's roof.
  if (!params.stairs) {
    const int nx = std::max(1, static_cast<int>(std::round(sl / params.stepfield_cell)));
    const int ny = std::max(1, static_cast<int>(std::round(W / params.stepfield_cell)));
    for (int i = 0; i < nx; ++i)
      for (int j = 0; j < ny; ++j) {
        const double level = std::floor(rng.uniform() * 3.0) + 1.0;  // 1..3
        const double top = params.stepfield_max_height * level / 3.0;
        m.add_box(v3(bl + sl * i / nx, W * j / ny, 0), v3(bl + sl * (i + 1) / nx, W * (j + 1) / ny, top),
                  Surface::kStepfield);
      }
  } else {
    const int n = std::max(2, static_cast<int>(std::round(h / 0.15)));
    for (int k = 0; k < n; ++k)
      m.add_box(v3(bl + sl * k / n, 0.2, 0), v3(bl + sl * (k + 1) / n, W - 0.2, h * (k + 1) / n), Surface::kStairs);
  }
  a.rough.push_back(RoughZone{{bl, 0.0}, {bl + sl, W}});

  if (params.second_level) {
    // Railing around the east block's roof, with a gap where the stairs arrive, and two objects on it.
    const double rh = 0.3, rt = 0.03;
    const double x0 = bl + sl, x1 = L;
    m.add_box(v3(x0, 0, h), v3(x1, rt, h + rh), Surface::kLevel2);
    m.add_box(v3(x0, W - rt, h), v3(x1, W, h + rh), Surface::kLevel2);
    m.add_box(v3(x1 - rt, 0, h), v3(x1, W, h + rh), Surface::kLevel2);
    for (int k = 0; k < 2; ++k) {
      const double cx = rng.uniform(x0 + 0.4, x1 - 0.4), cy = rng.uniform(0.4, W - 0.4);
      const double s = rng.uniform(0.15, 0.3);
      m.add_box(v3(cx - s, cy - s, h), v3(cx + s, cy + s, h + rng.uniform(0.2, 0.5)), Surface::kLevel2);
    }
  }

  // Ramps. South lane (y in [-pw, 0]): two wedges across the lane, sloping
  // opposite ways. North lane (y in [W, W + pw]): two ridges of two ramps each.
  const double rl = params.ramp_length;
  if (params.sideways_ramps) {
    const float rise = static_cast<float>(pw * std::tan(params.ramp_deg * kDeg));
    const double xs[2] = {0.6, L - 0.6 - rl};
    for (int k = 0; k < 2; ++k) {
      m.add_wedge(static_cast<float>(xs[k]), static_cast<float>(xs[k] + rl), static_cast<float>(-pw), 0.0f, 0.0f,
                  rise, 1, k == 0, Surface::kRamp);
      a.rough.push_back(RoughZone{{xs[k], -pw}, {xs[k] + rl, 0.0}});
    }
  }
  if (params.ridge_ramps) {
    const float rise = static_cast<float>(rl * std::tan(params.ramp_deg * kDeg));
    const double xs[2] = {0.5, L - 0.5 - 2.0 * rl};
    for (int k = 0; k < 2; ++k) {
      const auto x0 = static_cast<float>(xs[k]), x1 = static_cast<float>(xs[k] + rl),
                 x2 = static_cast<float>(xs[k] + 2.0 * rl);
      m.add_wedge(x0, x1, static_cast<float>(W), static_cast<float>(W + pw), 0.0f, rise, 0, true, Surface::kRamp);
      m.add_wedge(x1, x2, static_cast<float>(W), static_cast<float>(W + pw), 0.0f, rise, 0, false, Surface::kRamp);
      a.rough.push_back(RoughZone{{xs[k], W}, {xs[k] + 2.0 * rl, W + pw}});
    }
  }
  if (params.steep_ramps) {
    const double len = 0.6;
    const float rise = static_cast<float>(len * std::tan(params.steep_ramp_deg * kDeg));
    const double y0 = 0.5 * W - len;
    const auto xa = static_cast<float>(L), xb = static_cast<float>(L + pw);
    m.add_wedge(xa, xb, static_cast<float>(y0), static_cast<float>(y0 + len), 0.0f, rise, 1, true, Surface::kRamp);
    m.add_wedge(xa, xb, static_cast<float>(y0 + len), static_cast<float>(y0 + 2 * len), 0.0f, rise, 1, false,
                Surface::kRamp);
    a.rough.push_back(RoughZone{{L, y0}, {L + pw, y0 + 2 * len}});
  }

  // Wall faces along the lanes, for clutter and fiducials.
  std::vector<Face> faces = {
      {1, -pw, +1, -pw, L + pw},     {1, W + pw, -1, -pw, L + pw},  // outer south, north
      {0, -pw, +1, -pw, W + pw},     {0, L + pw, -1, -pw, W + pw},  // outer west, east
      {1, 0.0, -1, 0.0, bl},         {1, W, +1, 0.0, bl},         {0, 0.0, -1, 0.0, W},  // block A
      {1, 0.0, -1, bl + sl, L},      {1, W, +1, bl + sl, L},      {0, L, +1, 0.0, W},    // block B
  };
  double total = 0.0;
  for (const Face& f : faces) total += f.hi - f.lo;
  auto pick_face = [&]() -> const Face& {
    double u = rng.uniform() * total;
    for (const Face& f : faces) {
      if (u < f.hi - f.lo) return f;
      u -= f.hi - f.lo;
    }
    return faces.back();
  };
  std::vector<Rect> taken;
  for (const RoughZone& z : a.rough) taken.push_back(Rect{z.lo, z.hi});
  const std::size_t rough_count = taken.size();
  auto free_spot = [&](const Rect& r, double margin) {
    for (std::size_t i = 0; i < taken.size(); ++i)
      if (r.overlaps(taken[i], i < rough_count ? 0.15 : margin)) return false;
    return true;
  };
  for (int n = 0; n < params.clutter_boxes; ++n) {
    for (int attempt = 0; attempt < 30; ++attempt) {
      const Face& f = pick_face();
      const double along = rng.uniform(0.1, 0.45), depth = rng.uniform(0.06, 0.22), height = rng.uniform(0.08, 0.7);
      if (f.hi - f.lo < along + 0.4) continue;
      const double u = rng.uniform(f.lo + 0.2, f.hi - 0.2 - along);
      const Rect r = box_at_face(f, u, along, depth);
      if (!free_spot(r, 0.05)) continue;
      taken.push_back(r);
      m.add_box(v3(r.lo.x(), r.lo.y(), 0), v3(r.hi.x(), r.hi.y(), std::min(height, h)), Surface::kClutter);
      break;
    }
  }
  const double fs = params.fiducial_size;
  for (int n = 0; n < params.fiducials; ++n) {
    for (int attempt = 0; attempt < 30; ++attempt) {
      const Face& f = pick_face();
      if (f.hi - f.lo < fs + 0.4) continue;
      const double u = rng.uniform(f.lo + 0.2, f.hi - 0.2 - fs);
      const double z = rng.uniform(0.15, h - 0.15 - fs);
      const Rect r = box_at_face(f, u, fs, fs);
      if (!free_spot(r, 0.1)) continue;
      taken.push_back(r);
      const auto idx = static_cast<std::int32_t>(a.fiducials.size());
      m.add_box(v3(r.lo.x(), r.lo.y(), z), v3(r.hi.x(), r.hi.y(), z + fs), Surface::kFiducial, idx);
      Fiducial fid;
      fid.half_size = 0.5 * fs;
      fid.normal = Eigen::Vector3d::Zero();
      fid.normal[f.axis] = f.sign;
      const Eigen::Vector2d c2 = 0.5 * (r.lo + r.hi);
      fid.front_center = Eigen::Vector3d(c2.x(), c2.y(), z + 0.5 * fs);
      fid.front_center[f.axis] = f.c + f.sign * fs;
      a.fiducials.push_back(fid);
      break;
    }
  }

  a.loop = {{-0.5 * pw, -0.5 * pw}, {L + 0.5 * pw, -0.5 * pw}, {L + 0.5 * pw, W + 0.5 * pw}, {-0.5 * pw, W + 0.5 * pw}};
  a.bvh = Bvh(m);
  return a;
}

FiducialScore score_fiducials(const Arena& arena, const PointCloud& map_world, double tolerance,
                              std::size_t min_points) {
  FiducialScore s;
  s.points.assign(arena.fiducials.size(), 0);
  for (const Point3f& pf : map_world.points) {
    const Eigen::Vector3d p = pf.cast<double>();
    for (std::size_t i = 0; i < arena.fiducials.size(); ++i) {
      const Fiducial& f = arena.fiducials[i];
      const Eigen::Vector3d d = p - f.front_center;
      const double off = f.normal.dot(d);
      if (std::abs(off) > tolerance) continue;
      if ((d - off * f.normal).lpNorm<Eigen::Infinity>() <= f.half_size + tolerance) ++s.points[i];
    }
  }
  for (std::size_t c : s.points)
    if (c >= min_points) ++s.seen;
  return s;
}

double distance_to_arena(const Arena& arena, const Eigen::Vector3f& p) {
  float best = std::numeric_limits<float>::infinity();
  for (std::size_t t = 0; t < arena.mesh.size(); ++t) best = std::min(best, squared_distance_to_triangle(arena.mesh, t, p));
  return std::sqrt(static_cast<double>(best));
}

}  // namespace rescuemap
