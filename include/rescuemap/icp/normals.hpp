#pragma once
// Surface normals by principal component analysis of each point's k nearest
// neighbours (Hoppe et al., "Surface reconstruction from unorganized points",
// SIGGRAPH 1992): the eigenvector of the smallest eigenvalue of the
// neighbourhood covariance. Needed by the point-to-plane minimiser.

#include <span>
#include <vector>

#include <Eigen/Core>

#include "rescuemap/core/point_cloud.hpp"
#include "rescuemap/search/nn_index.hpp"

namespace rescuemap {

struct NormalParams {
  int k = 10;             // neighbours including the point itself, [3, 1000]
  double max_dist = 0.0;  // m, neighbours farther away are ignored; 0 = unbounded
  int threads = 1;        // explicit; results identical for any count
  // Normals are flipped to face this point (the sensor, in the cloud's frame).
  Eigen::Vector3d viewpoint = Eigen::Vector3d::Zero();
  void validate() const;  // throws InvalidArgument naming the field and range
};

// One unit normal per point, or (0, 0, 0) where fewer than 3 neighbours were
// found or the neighbourhood is collinear (no plane defined); the
// point-to-plane minimiser skips those. `index` must be built over `points`.
std::vector<Point3f> estimate_normals(std::span<const Point3f> points, const NearestNeighborIndex& index,
                                      const NormalParams& params);
// The same over a k-NN tree of its own (a target's normals when no index is at hand,
// as estimate_covariances(points, params) for GICP).
std::vector<Point3f> estimate_normals(std::span<const Point3f> points, const NormalParams& params);

}  // namespace rescuemap
