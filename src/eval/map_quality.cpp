// GCC 12's -Wnull-dereference fires inside nanoflann's inlined std::vector
// growth (allocator paths it cannot prove non-null); off for this file only,
// before any include so the std headers are covered too.
#pragma GCC diagnostic ignored "-Wnull-dereference"

#include "rescuemap/eval/map_quality.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <numbers>
#include <string>
#include <utility>

#include <Eigen/Eigenvalues>
#include <nanoflann.hpp>

#include "rescuemap/core/error.hpp"
#include "detail/median.hpp"
#include "rescuemap/core/parallel.hpp"

namespace rescuemap {

namespace {

// nanoflann over the merged map (a private, fixed-radius use: the search layer's
// factory returns sorted Neighbor vectors, which we do not need here).
struct MapAdaptor {
  const std::vector<Point3f>* points;
  std::size_t kdtree_get_point_count() const { return points->size(); }
  float kdtree_get_pt(std::uint32_t i, std::size_t dim) const { return (*points)[i][static_cast<Eigen::Index>(dim)]; }
  template <class Box>
  bool kdtree_get_bbox(Box&) const {
    return false;
  }
};
using MapTree =
    nanoflann::KDTreeSingleIndexAdaptor<nanoflann::L2_Simple_Adaptor<float, MapAdaptor, float, std::uint32_t>,
                                        MapAdaptor, 3, std::uint32_t>;

struct Moments {
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
  std::size_t n = 0;
};

// Two-pass mean and covariance (1/n) of the selected neighbours, relative to
// the query so large map coordinates lose no precision.
template <class Select>
Moments moments(const std::vector<Point3f>& pts, const std::vector<std::pair<std::uint32_t, float>>& nb,
                const Point3f& q, Select select) {
  Moments m;
  for (const auto& [idx, d2] : nb) {
    if (!select(idx)) continue;
    const Eigen::Vector3f d = pts[idx] - q;
    m.mean += d.cast<double>();
    ++m.n;
  }
  if (m.n == 0) return m;
  m.mean /= static_cast<double>(m.n);
  for (const auto& [idx, d2] : nb) {
    if (!select(idx)) continue;
    const Eigen::Vector3f df = pts[idx] - q;
    const Eigen::Vector3d d = df.cast<double>() - m.mean;
    m.cov += d * d.transpose();
  }
  m.cov /= static_cast<double>(m.n);
  return m;
}


}  // namespace

void MapQualityParams::validate() const {
  if (!(radius > 0.0 && radius <= 100.0))
    throw InvalidArgument("radius = " + std::to_string(radius) + " is out of range (0, 100] m");
  require_in_range("min_neighbors", min_neighbors, 3, 1e6);
  require_in_range("noise_floor", noise_floor, 0.0, 1.0);
  require_in_range("sample_step", sample_step, 1, 1e6);
  require_in_range("threads", threads, 1, 1024);
}

MapQualityResult map_quality(std::span<const std::span<const Point3f>> scans, std::span<const Transform> poses,
                             const MapQualityParams& params) {
  params.validate();
  if (scans.size() != poses.size())
    throw InvalidArgument("map_quality: " + std::to_string(scans.size()) + " scans but " +
                          std::to_string(poses.size()) + " poses");

  // The map: every scan in the map frame, with the scan each point came from.
  std::vector<Point3f> map;
  std::vector<std::uint32_t> label;
  std::size_t total = 0;
  for (const auto& s : scans) total += s.size();
  if (total == 0) throw InvalidArgument("map_quality: the scans hold no points");
  if (total >= std::numeric_limits<std::uint32_t>::max())
    throw InvalidArgument("map_quality: more than 2^32 points; use sample_step and fewer scans");
  map.reserve(total);
  label.reserve(total);
  for (std::size_t i = 0; i < scans.size(); ++i) {
    const Eigen::Matrix3d R = poses[i].linear();
    const Eigen::Vector3d t = poses[i].translation();
    for (const Point3f& p : scans[i]) {
      if (!p.allFinite())
        throw InvalidArgument("map_quality: scan " + std::to_string(i) + " has a non-finite point");
      map.push_back((R * p.cast<double>() + t).cast<float>());
      label.push_back(static_cast<std::uint32_t>(i));
    }
  }

  MapQualityResult result;
  result.map_points = total;
  const auto step = static_cast<std::size_t>(params.sample_step);
  const std::size_t queries = (total + step - 1) / step;
  result.queries = queries;

  const MapAdaptor adaptor{&map};
  const MapTree tree(3, adaptor, nanoflann::KDTreeSingleIndexAdaptorParams(16));
  const float r2 = static_cast<float>(params.radius * params.radius);
  const auto min_n = static_cast<std::size_t>(params.min_neighbors);
  const double floor2 = params.noise_floor * params.noise_floor;
  const double log_2pie = std::log(2.0 * std::numbers::pi * std::numbers::e);

  // Per-query results, reduced in query order afterwards so the figures do not
  // depend on the thread count.
  std::vector<double> entropy(queries, MapQualityResult::kNaN);
  std::vector<double> residual(queries, MapQualityResult::kNaN);

  auto run = [&](std::size_t begin, std::size_t end) {
    std::vector<std::pair<std::uint32_t, float>> nb;
    nanoflann::SearchParams sp(32, 0.0f, false);  // unsorted: we only accumulate moments
    for (std::size_t k = begin; k < end; ++k) {
      const std::size_t qi = k * step;
      const Point3f& q = map[qi];
      nb.clear();
      tree.radiusSearch(q.data(), r2, nb, sp);
      if (params.entropy && nb.size() >= min_n) {
        Moments m = moments(map, nb, q, [](std::uint32_t) { return true; });
        m.cov.diagonal().array() += floor2;
        const double det = m.cov.determinant();
        if (det > 0.0 && std::isfinite(det)) entropy[k] = 0.5 * (3.0 * log_2pie + std::log(det));
      }
      if (params.plane_residual) {
        const std::uint32_t own = label[qi];
        const Moments m = moments(map, nb, q, [&](std::uint32_t j) { return label[j] != own; });
        if (m.n >= min_n) {
          // Plane normal: eigenvector of the smallest eigenvalue (ascending order).
          Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(m.cov);
          const Eigen::Vector3d n = es.eigenvectors().col(0);
          residual[k] = std::abs(n.dot(-m.mean));  // the query sits at the origin of the local frame
        }
      }
    }
  };
  for_each_range(params.threads, queries, 256, run);

  if (params.entropy) {
    double sum = 0.0;
    for (double h : entropy)
      if (!std::isnan(h)) {
        sum += h;
        ++result.entropy_points;
      }
    result.entropy_skipped = queries - result.entropy_points;
    if (result.entropy_points > 0) result.mean_map_entropy = sum / static_cast<double>(result.entropy_points);
  }
  if (params.plane_residual) {
    std::vector<std::vector<double>> per_scan(scans.size());
    std::vector<double> all;
    for (std::size_t k = 0; k < queries; ++k) {
      if (std::isnan(residual[k])) continue;
      per_scan[label[k * step]].push_back(residual[k]);
      all.push_back(residual[k]);
    }
    result.plane_points = all.size();
    result.plane_skipped = queries - all.size();
    result.plane_residual_median = detail::median_of(std::move(all));
    result.scan_plane_median.resize(scans.size(), MapQualityResult::kNaN);
    result.scan_plane_points.resize(scans.size(), 0);
    double sum = 0.0;
    std::size_t used = 0;
    for (std::size_t i = 0; i < scans.size(); ++i) {
      result.scan_plane_points[i] = per_scan[i].size();
      result.scan_plane_median[i] = detail::median_of(std::move(per_scan[i]));
      if (!std::isnan(result.scan_plane_median[i])) {
        sum += result.scan_plane_median[i];
        ++used;
      }
    }
    if (used > 0) result.plane_residual_mean_of_medians = sum / static_cast<double>(used);
  }
  return result;
}

MapQualityResult map_quality(std::span<const PointCloud> scans, std::span<const Transform> poses,
                             const MapQualityParams& params) {
  std::vector<std::span<const Point3f>> views;
  views.reserve(scans.size());
  for (const PointCloud& c : scans) views.emplace_back(c.points);
  return map_quality(std::span<const std::span<const Point3f>>(views), poses, params);
}

}  // namespace rescuemap
