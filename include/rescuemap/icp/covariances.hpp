#pragma once
// Per-point covariances for Generalized-ICP (Segal, Haehnel & Thrun,
// "Generalized-ICP", RSS 2009, §III-B): the covariance of each point's k
// nearest neighbours, regularised to the "plane-to-plane" model by replacing
// its eigenvalues with (ε, 1, 1) along the eigenvectors (smallest first):
//   C = U diag(ε, 1, 1) Uᵀ.
// The regularisation makes the covariance independent of the sampling density
// and of the unit (the minimiser only sees ratios), which is why GICP converges
// the same on a mm-scale bunny and a metre-scale outdoor scan.
//
// Covariances depend on the cloud only, not on the pose: compute them once per
// cloud (e.g. once per map, see RegistrationTarget::covariances) and reuse them.

#include <span>
#include <vector>

#include <Eigen/Core>

#include "rescuemap/core/point_cloud.hpp"
#include "rescuemap/search/nn_index.hpp"

namespace rescuemap {

using Covariance3f = Eigen::Matrix3f;

// A point's covariance in another frame, for p' = R p + t: C' = R C Rᵀ (the translation
// does not change it). The map keeps its points' covariances turned into the map frame
// and turns them again when a closure moves their scan.
inline Covariance3f rotate_covariance(const Eigen::Matrix3f& R, const Covariance3f& C) { return R * C * R.transpose(); }

struct CovarianceParams {
  int k = 20;              // neighbours including the point itself, [3, 1000] (Open3D's GICP default is 20)
  double epsilon = 1e-3;   // eigenvalue along the normal relative to 1 in the plane, (0, 1] (Segal et al. use 1e-3)
  double max_dist = 0.0;   // m, neighbours farther away are ignored; 0 = unbounded
  int threads = 1;         // explicit; results identical for any count
  void validate() const;   // throws InvalidArgument naming the field and range
};

// One regularised covariance per point. Where fewer than 3 neighbours were
// found the covariance is the identity (an isotropic point: GICP degrades to
// point-to-point there). `index` must be built over `points`.
std::vector<Covariance3f> estimate_covariances(std::span<const Point3f> points, const NearestNeighborIndex& index,
                                               const CovarianceParams& params);

// Same for a cloud without an index: builds a kd-tree tuned for the k-NN (knn_tree_params).
std::vector<Covariance3f> estimate_covariances(std::span<const Point3f> points, const CovarianceParams& params);

}  // namespace rescuemap
