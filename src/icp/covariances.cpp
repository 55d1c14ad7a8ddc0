#include "rescuemap/icp/covariances.hpp"

#include <limits>
#include <string>

#include <Eigen/Eigenvalues>

#include "rescuemap/search/detail/neighbourhood.hpp"
#include "rescuemap/core/error.hpp"
#include "rescuemap/core/parallel.hpp"
#include "rescuemap/search/kdtree.hpp"

namespace rescuemap {

void CovarianceParams::validate() const {
  require_in_range("covariance.k", k, 3, 1000);
  require_in_range("covariance.epsilon", epsilon, 1e-9, 1.0);
  require_in_range("covariance.max_dist", max_dist, 0.0, 1e6);
  require_in_range("covariance.threads", threads, 1, 1024);
}

std::vector<Covariance3f> estimate_covariances(std::span<const Point3f> points, const NearestNeighborIndex& index,
                                               const CovarianceParams& params) {
  params.validate();
  if (index.size() != points.size())
    throw InvalidArgument("estimate_covariances: index has " + std::to_string(index.size()) + " points, cloud has " +
                          std::to_string(points.size()));
  std::vector<Covariance3f> out(points.size(), Covariance3f::Identity());
  const float max_dist =
      params.max_dist > 0.0 ? static_cast<float>(params.max_dist) : std::numeric_limits<float>::infinity();
  const auto k = static_cast<std::size_t>(params.k);
  const Eigen::Vector3d reg(params.epsilon, 1.0, 1.0);
  auto run = [&](std::size_t begin, std::size_t end) {
    std::vector<Neighbor> nb;
    for (std::size_t i = begin; i < end; ++i) {
      index.knn(points[i], k, max_dist, nb);
      if (nb.size() < 3) continue;
      const Eigen::Matrix3d cov = detail::neighbourhood_covariance(points, nb, points[i].cast<double>());
      // The closed-form 3x3 solver (ascending eigenvalues): only the smallest eigenvector,
      // the normal, matters below, and it is exact enough for a plane patch; the iterative
      // QR solver cost about 5 % of a GICP call that estimates both clouds' covariances.
      Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig;
      eig.computeDirect(cov);
      // All neighbours coincident (e.g. invalid returns stacked at one spot):
      // no surface to model, keep the isotropic identity.
      if (!(eig.eigenvalues()(2) > 0.0)) continue;
      // Segal et al. 2009, §III-B: keep the eigenvectors, replace the
      // eigenvalues by (ε, 1, 1) — every neighbourhood becomes a plane patch.
      const Eigen::Matrix3d U = eig.eigenvectors();
      out[i] = (U * reg.asDiagonal() * U.transpose()).cast<float>();
    }
  };
  constexpr std::size_t kBlock = 1024;  // each covariance depends only on its own neighbourhood
  for_each_range(params.threads, points.size(), kBlock, run);
  return out;
}

std::vector<Covariance3f> estimate_covariances(std::span<const Point3f> points, const CovarianceParams& params) {
  params.validate();
  if (points.empty()) return {};
  // A tree of its own, tuned for the k-NN (knn_tree_params); the neighbours are the same
  // as any exact index's.
  KdTree tree(knn_tree_params());
  tree.build(points);
  return estimate_covariances(points, tree, params);
}

}  // namespace rescuemap
