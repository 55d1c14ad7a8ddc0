#pragma once
// Covariance of a point's neighbourhood (its k nearest neighbours from the search
// layer), shared by the normal (Hoppe et al. 1992) and GICP covariance (Segal et al.
// 2009) estimators and the terrain's dynamic-point surfaces.

#include <span>
#include <vector>

#include <Eigen/Core>

#include "rescuemap/core/point_cloud.hpp"
#include "rescuemap/search/neighbor.hpp"

namespace rescuemap::detail {

// Covariance of points[nb[j].index], accumulated relative to `p` (small
// numbers, no cancellation far from the origin). nb must not be empty.
inline Eigen::Matrix3d neighbourhood_covariance(std::span<const Point3f> points, const std::vector<Neighbor>& nb,
                                                const Eigen::Vector3d& p) {
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  Eigen::Matrix3d sum = Eigen::Matrix3d::Zero();
  for (const Neighbor& n : nb) {
    const Eigen::Vector3d q = points[n.index].cast<double>() - p;
    mean += q;
    sum.noalias() += q * q.transpose();
  }
  const double cnt = static_cast<double>(nb.size());
  mean /= cnt;
  return sum / cnt - mean * mean.transpose();
}

}  // namespace rescuemap::detail
