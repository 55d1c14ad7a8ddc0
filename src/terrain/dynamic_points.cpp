#include "rescuemap/terrain/dynamic_points.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <memory>
#include <unordered_map>

#include <Eigen/Eigenvalues>

#include "rescuemap/core/error.hpp"
#include "rescuemap/core/grid_walk.hpp"
#include "rescuemap/core/parallel.hpp"
#include "rescuemap/core/units.hpp"
#include "rescuemap/core/voxel_key.hpp"
#include "rescuemap/search/detail/neighbourhood.hpp"
#include "rescuemap/search/factory.hpp"
#include "rescuemap/terrain/terrain_schema.hpp"

namespace rescuemap {

void DynamicPointsParams::validate() const {
  config::check(dynamic_points_schema(), *this, "dynamic.");  // every range, threads included (terrain_schema.hpp)
}

namespace {

// Every point of every scan, its normal and its scan, sorted by voxel so that a
// voxel's points are one contiguous run (CSR layout; the table maps a voxel's key
// to its run).
struct PointGrid {
  double inv = 0.0;
  std::vector<Point3f> points, normals;
  std::vector<float> radius;                  // of the disc each point stands for
  std::vector<std::uint32_t> scan, original;  // scan of each sorted point; its index within that scan
  std::unordered_map<std::uint64_t, std::pair<std::uint32_t, std::uint32_t>> runs;
  // A dense bit per voxel of the bounding box, when it is small enough: most voxels a
  // beam walks are empty, and a bit test is cheaper than a hash lookup.
  std::int64_t lo[3] = {0, 0, 0}, dim[3] = {0, 0, 0};
  std::vector<std::uint64_t> occupied;

  bool may_hold(std::int64_t x, std::int64_t y, std::int64_t z) const {
    if (occupied.empty()) return true;
    x -= lo[0];
    y -= lo[1];
    z -= lo[2];
    if (x < 0 || y < 0 || z < 0 || x >= dim[0] || y >= dim[1] || z >= dim[2]) return false;
    const std::uint64_t bit = static_cast<std::uint64_t>((z * dim[1] + y) * dim[0] + x);
    return (occupied[bit >> 6] >> (bit & 63)) & 1u;
  }
};

// Per scan: each point's surface normal (zero: none) and the radius of its disc.
struct Surfaces {
  std::vector<Point3f> normals;
  std::vector<float> radius;
};

PointGrid build_grid(std::span<const ScanBeams> scans, const std::vector<Surfaces>& surf, double voxel) {
  PointGrid g;
  g.inv = 1.0 / voxel;
  struct Entry {
    std::uint64_t key;
    std::uint32_t scan, index;
  };
  std::vector<Entry> entries;
  std::int64_t lo[3] = {std::numeric_limits<std::int64_t>::max(), std::numeric_limits<std::int64_t>::max(),
                        std::numeric_limits<std::int64_t>::max()};
  std::int64_t hi[3] = {std::numeric_limits<std::int64_t>::min(), std::numeric_limits<std::int64_t>::min(),
                        std::numeric_limits<std::int64_t>::min()};
  for (std::size_t s = 0; s < scans.size(); ++s)
    for (std::size_t i = 0; i < scans[s].points.size(); ++i) {
      const Point3f& p = scans[s].points[i];
      if (!p.allFinite() || surf[s].normals[i].isZero()) continue;  // no plane: nothing a beam can cross
      const std::int64_t c[3] = {voxel_coord(p.x(), g.inv), voxel_coord(p.y(), g.inv), voxel_coord(p.z(), g.inv)};
      if (!voxel_packable(c[0], c[1], c[2])) continue;
      for (int a = 0; a < 3; ++a) {
        lo[a] = std::min(lo[a], c[a]);
        hi[a] = std::max(hi[a], c[a]);
      }
      entries.push_back({pack_voxel(c[0], c[1], c[2]), static_cast<std::uint32_t>(s), static_cast<std::uint32_t>(i)});
    }
  std::sort(entries.begin(), entries.end(), [](const Entry& a, const Entry& b) {
    return a.key != b.key ? a.key < b.key : (a.scan != b.scan ? a.scan < b.scan : a.index < b.index);
  });
  g.points.reserve(entries.size());
  g.normals.reserve(entries.size());
  g.radius.reserve(entries.size());
  g.scan.reserve(entries.size());
  g.original.reserve(entries.size());
  for (std::size_t k = 0; k < entries.size();) {
    std::size_t e = k;
    while (e < entries.size() && entries[e].key == entries[k].key) ++e;
    g.runs.emplace(entries[k].key, std::pair{static_cast<std::uint32_t>(k), static_cast<std::uint32_t>(e)});
    for (std::size_t m = k; m < e; ++m) {
      g.points.push_back(scans[entries[m].scan].points[entries[m].index]);
      g.normals.push_back(surf[entries[m].scan].normals[entries[m].index]);
      g.radius.push_back(surf[entries[m].scan].radius[entries[m].index]);
      g.scan.push_back(entries[m].scan);
      g.original.push_back(entries[m].index);
    }
    k = e;
  }
  if (!entries.empty()) {
    double cells = 1.0;
    for (int a = 0; a < 3; ++a) {
      g.lo[a] = lo[a];
      g.dim[a] = hi[a] - lo[a] + 1;
      cells *= static_cast<double>(g.dim[a]);
    }
    if (cells <= double(1ull << 31)) {  // at most 256 MiB of bits; else every voxel is looked up
      g.occupied.assign(static_cast<std::size_t>((cells + 63) / 64), 0);
      for (const Entry& e : entries) {
        const Point3f& p = scans[e.scan].points[e.index];
        const std::uint64_t bit = static_cast<std::uint64_t>(
            ((voxel_coord(p.z(), g.inv) - lo[2]) * g.dim[1] + (voxel_coord(p.y(), g.inv) - lo[1])) * g.dim[0] +
            (voxel_coord(p.x(), g.inv) - lo[0]));
        g.occupied[bit >> 6] |= std::uint64_t{1} << (bit & 63);
      }
    }
  }
  return g;
}

// The normal of each point's surface, facing the sensor, from the principal axes of
// its k nearest neighbours in its own scan (Hoppe et al. 1992); zero where the
// neighbourhood is no plane: fewer than 5 neighbours, a line (a nodding scanner's
// single scan line: its "normal" would be any direction across the line) or a
// blob (vegetation, the normal ill-defined). Such points are never marked.
// The disc's radius is the distance to the 4th-nearest other point, the scan's
// sample spacing there (at most disc_radius): a beam through the surface passes
// within about that of a point, while a beam passing beside an edge (a box's
// corner, a wall's end) crosses the plane beyond it, outside the edge points' discs.
Surfaces surface_normals(const ScanBeams& scan, const DynamicPointsParams& params) {
  Surfaces out;
  out.normals.assign(scan.points.size(), Point3f::Zero());
  out.radius.assign(scan.points.size(), 0.0f);
  std::vector<Point3f>& normals = out.normals;
  std::vector<Point3f> pts;
  std::vector<std::size_t> where;
  for (std::size_t i = 0; i < scan.points.size(); ++i)
    if (scan.points[i].allFinite()) {
      pts.push_back(scan.points[i]);
      where.push_back(i);
    }
  if (pts.size() < 3) return out;
  const std::unique_ptr<NearestNeighborIndex> index = make_nn_index("kdtree");
  index->build(pts);
  const std::size_t k = static_cast<std::size_t>(params.normal_k);
  const float max_dist = static_cast<float>(params.normal_max_dist);
  for_each_range(params.threads, pts.size(), 4096, [&](std::size_t begin, std::size_t end) {
    std::vector<Neighbor> nb;
    for (std::size_t i = begin; i < end; ++i) {
      index->knn(pts[i], k, max_dist, nb);
      if (nb.size() < 5) continue;
      const Eigen::Matrix3d C = detail::neighbourhood_covariance(pts, nb, pts[i].cast<double>());
      const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(C);
      const Eigen::Vector3d l = es.eigenvalues();  // ascending
      if (!(l(2) > 0.0) || l(1) < params.min_planarity * l(2) || l(0) > params.max_flatness * l(1)) continue;
      Eigen::Vector3d n = es.eigenvectors().col(0);
      if (n.dot(scan.origin - pts[i].cast<double>()) < 0.0) n = -n;
      normals[where[i]] = n.cast<float>();
      out.radius[where[i]] = std::min(std::sqrt(nb[4].sq_dist), static_cast<float>(params.disc_radius));
    }
  });
  return out;
}

}  // namespace

DynamicPointsResult find_dynamic_points(std::span<const ScanBeams> scans, const DynamicPointsParams& params) {
  params.validate();
  DynamicPointsResult r;
  r.dynamic.resize(scans.size());
  r.removed_per_scan.assign(scans.size(), 0);
  for (std::size_t s = 0; s < scans.size(); ++s) {
    r.dynamic[s].assign(scans[s].points.size(), 0);
    r.points += scans[s].points.size();
  }
  if (scans.size() < 2) return r;

  // Normals per scan, facing its own sensor (a point's surface as its scan saw it).
  std::vector<Surfaces> surf(scans.size());
  for (std::size_t s = 0; s < scans.size(); ++s) surf[s] = surface_normals(scans[s], params);
  const PointGrid grid = build_grid(scans, surf, params.voxel_size);

  const double margin = params.behind_margin;
  const double min_cos = std::sin(params.min_incidence_deg * kDeg);
  // Per beam-casting scan, the sorted points (grid order) its beams cross; each
  // scan writes only its own list, so the result does not depend on the threads.
  std::vector<std::vector<std::uint32_t>> crossed(scans.size());
  std::vector<std::size_t> beams(scans.size(), 0), hits(scans.size(), 0);
  for_each_block(params.threads, scans.size(), [&](std::size_t b) {
    const Eigen::Vector3d o = scans[b].origin;
    if (!o.allFinite()) return;  // no origin, no beams (its points are still tested against the others')
    std::vector<std::uint32_t>& out = crossed[b];
    for (const Point3f& pf : scans[b].points) {
      if (!pf.allFinite()) continue;
      const Eigen::Vector3d p = pf.cast<double>();
      const Eigen::Vector3d d = p - o;
      const double len = d.norm();
      if (!(len > 0.0)) continue;
      const Eigen::Vector3d u = d / len;
      ++beams[b];
      const Eigen::Vector3d walk_end = len > params.max_beam_length ? o + params.max_beam_length * u : p;
      walk_grid<3>(o, walk_end, grid.inv, [&](const std::array<std::int64_t, 3>& v, double, double) {
        const std::int64_t x = v[0], y = v[1], z = v[2];
        if (!voxel_packable(x, y, z) || !grid.may_hold(x, y, z)) return;
        const auto it = grid.runs.find(pack_voxel(x, y, z));
        if (it == grid.runs.end()) return;
        for (std::uint32_t m = it->second.first; m < it->second.second; ++m) {
          if (grid.scan[m] == b) continue;
          const Eigen::Vector3d q = grid.points[m].cast<double>();
          const Eigen::Vector3d n = grid.normals[m].cast<double>();
          const double cos_inc = std::abs(u.dot(n));
          if (cos_inc < min_cos) continue;  // grazing: close to the surface, not through it
          const double so = n.dot(o - q), sp = n.dot(p - q);
          if (so * sp >= 0.0 || std::abs(so) < margin || std::abs(sp) < margin) continue;
          const Eigen::Vector3d c = o + (so / (so - sp)) * d;
          const double rq = grid.radius[m];
          if ((c - q).squaredNorm() > rq * rq) continue;
          out.push_back(m);
          ++hits[b];
        }
      });
    }
    std::sort(out.begin(), out.end());
    out.erase(std::unique(out.begin(), out.end()), out.end());
  });
  std::vector<std::uint32_t> count(grid.points.size(), 0);
  for (std::size_t b = 0; b < scans.size(); ++b) {
    for (std::uint32_t m : crossed[b]) ++count[m];
    r.beams_traced += beams[b];
    r.crossings += hits[b];
  }
  for (std::size_t m = 0; m < count.size(); ++m)
    if (count[m] >= static_cast<std::uint32_t>(params.min_scans)) {
      r.dynamic[grid.scan[m]][grid.original[m]] = 1;
      ++r.removed_per_scan[grid.scan[m]];
      ++r.removed;
    }
  return r;
}

}  // namespace rescuemap
