#include "rescuemap/mapping/adaptive.hpp"

#include "rescuemap/mapping/mapper_schema.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

#include "rescuemap/core/error.hpp"
#include "rescuemap/mapping/voxel_reduce.hpp"
#include "rescuemap/search/kdtree.hpp"

namespace rescuemap {

void AdaptiveParams::validate() const {
  config::check(adaptive_schema(), *this, "adaptive.");  // the ranges, as a profile spells the keys
  if (max_max_dist > 0.0 && max_max_dist < min_max_dist)
    throw InvalidArgument("adaptive.max_max_dist must be at least adaptive.min_max_dist (or 0 = none)");
}

double model_deviation_m(const Transform& deviation, double range) {
  const double theta = rotation_angle(deviation);
  return 2.0 * range * std::sin(0.5 * theta) + translation_norm(deviation);
}

double range_quantile(std::span<const Point3f> points, double q) {
  std::vector<float> r;
  r.reserve(points.size());
  for (const Point3f& p : points)
    if (p.allFinite()) r.push_back(p.norm());
  if (r.empty()) return 0.0;
  const auto k = static_cast<std::size_t>(std::min(q, 1.0) * static_cast<double>(r.size() - 1));
  std::nth_element(r.begin(), r.begin() + static_cast<std::ptrdiff_t>(k), r.end());
  return static_cast<double>(r[k]);
}

double voxel_size_for_points(const PointCloud& cloud, int target) {
  if (cloud.size() <= static_cast<std::size_t>(target)) return 0.0;
  PointCloud xyz;  // the points only: the count does not need intensities
  xyz.points.reserve(cloud.size());
  for (const Point3f& p : cloud.points)
    if (p.allFinite()) xyz.points.push_back(p);
  if (xyz.size() <= static_cast<std::size_t>(target)) return 0.0;
  Point3f mn = xyz.points.front(), mx = xyz.points.front();
  for (const Point3f& p : xyz.points) {
    mn = mn.cwiseMin(p);
    mx = mx.cwiseMax(p);
  }
  // Between 1e-6 of the extent (every point its own voxel) and the extent (one voxel).
  double hi = std::max(static_cast<double>((mx - mn).maxCoeff()), 1e-9);
  double lo = 1e-6 * hi;
  VoxelParams vp;
  for (int it = 0; it < 30 && hi / lo > 1.01; ++it) {
    vp.size = std::sqrt(lo * hi);
    if (voxel_reduce(xyz, vp).size() > static_cast<std::size_t>(target)) lo = vp.size;
    else hi = vp.size;
  }
  return std::min(hi, 100.0);
}

double median_point_spacing(std::span<const Point3f> points) {
  std::vector<Point3f> finite;
  finite.reserve(points.size());
  for (const Point3f& p : points)
    if (p.allFinite()) finite.push_back(p);
  if (finite.size() < 2) return 0.0;
  KdTree tree;
  tree.build(finite);
  const std::size_t step = std::max<std::size_t>(1, finite.size() / 1000);
  std::vector<double> d;
  std::vector<Neighbor> nb;
  for (std::size_t i = 0; i < finite.size(); i += step) {
    tree.knn(finite[i], 2, std::numeric_limits<float>::infinity(), nb);
    if (nb.size() == 2) d.push_back(std::sqrt(static_cast<double>(nb[1].sq_dist)));
  }
  if (d.empty()) return 0.0;
  auto mid = d.begin() + static_cast<std::ptrdiff_t>(d.size() / 2);
  std::nth_element(d.begin(), mid, d.end());
  return *mid;
}

AdaptiveThreshold::AdaptiveThreshold(const AdaptiveParams& params, double voxel) : params_(params) {
  params_.validate();
  lower_ = params_.min_max_dist > 0.0 ? params_.min_max_dist : params_.min_voxels * voxel;
}

void AdaptiveThreshold::add(const Transform& deviation, double range) {
  const double d = model_deviation_m(deviation, range);
  if (!std::isfinite(d) || d < params_.min_motion) return;
  sum_sq_ += d * d;
  ++samples_;
}

double AdaptiveThreshold::sigma() const { return samples_ == 0 ? 0.0 : std::sqrt(sum_sq_ / samples_); }

double AdaptiveThreshold::max_dist() const {
  double d = samples_ == 0 ? params_.initial_max_dist : params_.sigma_factor * sigma();
  if (params_.max_max_dist > 0.0) d = std::min(d, params_.max_max_dist);
  // The ICP layer needs a positive distance (noise-free data can give σ = 0).
  return std::max({d, lower_, 1e-6});
}

}  // namespace rescuemap
