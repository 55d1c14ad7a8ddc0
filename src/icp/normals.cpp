#include "rescuemap/icp/normals.hpp"

#include <cmath>
#include <limits>
#include <string>

#include <Eigen/Eigenvalues>

#include "rescuemap/search/detail/neighbourhood.hpp"
#include "rescuemap/core/error.hpp"
#include "rescuemap/core/parallel.hpp"
#include "rescuemap/search/kdtree.hpp"

namespace rescuemap {

void NormalParams::validate() const {
  require_in_range("normals.k", k, 3, 1000);
  require_in_range("normals.max_dist", max_dist, 0.0, 1e6);
  require_in_range("normals.threads", threads, 1, 1024);
}

std::vector<Point3f> estimate_normals(std::span<const Point3f> points, const NearestNeighborIndex& index,
                                      const NormalParams& params) {
  params.validate();
  if (index.size() != points.size())
    throw InvalidArgument("estimate_normals: index has " + std::to_string(index.size()) + " points, cloud has " +
                          std::to_string(points.size()));
  std::vector<Point3f> normals(points.size(), Point3f::Zero());
  const float max_dist =
      params.max_dist > 0.0 ? static_cast<float>(params.max_dist) : std::numeric_limits<float>::infinity();
  const auto k = static_cast<std::size_t>(params.k);
  auto run = [&](std::size_t begin, std::size_t end) {
    std::vector<Neighbor> nb;
    for (std::size_t i = begin; i < end; ++i) {
      index.knn(points[i], k, max_dist, nb);
      if (nb.size() < 3) continue;
      const Eigen::Vector3d p = points[i].cast<double>();
      const Eigen::Matrix3d cov = detail::neighbourhood_covariance(points, nb, p);
      const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(cov);  // ascending
      // Collinear neighbourhood: the two smallest eigenvalues are both ~0, no plane.
      if (!(eig.eigenvalues()(1) > 1e-6 * eig.eigenvalues()(2))) continue;
      Eigen::Vector3d n = eig.eigenvectors().col(0);
      if (n.dot(params.viewpoint - p) < 0.0) n = -n;
      normals[i] = n.normalized().cast<float>();
    }
  };
  constexpr std::size_t kBlock = 1024;  // fixed blocks: each normal depends only on its own neighbourhood
  for_each_range(params.threads, points.size(), kBlock, run);
  return normals;
}

std::vector<Point3f> estimate_normals(std::span<const Point3f> points, const NormalParams& params) {
  params.validate();
  if (points.empty()) return {};
  // A tree tuned for the k-NN (knn_tree_params); the neighbours are the same as any
  // exact index's.
  KdTree tree(knn_tree_params());
  tree.build(points);
  return estimate_normals(points, tree, params);
}

}  // namespace rescuemap
