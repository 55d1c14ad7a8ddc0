#include "rescuemap/core/point_cloud.hpp"

#include <limits>
#include <string>

#include "rescuemap/core/error.hpp"

namespace rescuemap {

void PointCloud::check_consistent() const {
  if (!intensity.empty() && intensity.size() != points.size())
    throw InvalidArgument("point cloud: " + std::to_string(intensity.size()) + " intensities for " +
                          std::to_string(points.size()) + " points");
  if (!normals.empty() && normals.size() != points.size())
    throw InvalidArgument("point cloud: " + std::to_string(normals.size()) + " normals for " +
                          std::to_string(points.size()) + " points");
}

void PointCloud::filter(const std::vector<bool>& keep) {
  check_consistent();
  if (keep.size() != points.size())
    throw InvalidArgument("PointCloud::filter: mask size " + std::to_string(keep.size()) + " != " +
                          std::to_string(points.size()) + " points");
  std::size_t out = 0;
  for (std::size_t i = 0; i < points.size(); ++i) {
    if (!keep[i]) continue;
    points[out] = points[i];
    if (has_intensity()) intensity[out] = intensity[i];
    if (has_normals()) normals[out] = normals[i];
    ++out;
  }
  points.resize(out);
  if (has_intensity()) intensity.resize(out);
  if (has_normals()) normals.resize(out);
}

BoundingBox bounding_box(const PointCloud& cloud) {
  BoundingBox box;
  if (cloud.empty()) return box;
  box.min.setConstant(std::numeric_limits<double>::infinity());
  box.max.setConstant(-std::numeric_limits<double>::infinity());
  for (const auto& p : cloud.points) {
    const Eigen::Vector3d q = p.cast<double>();
    box.min = box.min.cwiseMin(q);
    box.max = box.max.cwiseMax(q);
  }
  return box;
}

}  // namespace rescuemap
