#pragma once
// Point-to-point / point-to-plane ICP (Besl & McKay 1992), SYSTEM.md §4.
//
// Loop: (1) for every source point, transformed by the current estimate, find
// the closest target point within the current maximum distance; (2) solve the
// closed-form minimiser on those pairs; (3) update the estimate; (4) stop when
// |MSE_k-1 − MSE_k| < epsilon or after max_iterations.

#include <cstddef>
#include <span>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "rescuemap/core/point_cloud.hpp"
#include "rescuemap/core/transform.hpp"
#include "rescuemap/icp/icp_params.hpp"
#include "rescuemap/search/nn_index.hpp"

namespace rescuemap {

// The model set M. Points are stored relative to `origin` (metres, in the
// target frame), so clouds far from the frame origin keep float precision:
// a target point is origin + points[i]. The index was built over `points`.
struct RegistrationTarget {
  const NearestNeighborIndex* index = nullptr;
  std::span<const Point3f> points;
  std::span<const Point3f> normals;  // required by the point-to-plane minimiser only
  Eigen::Vector3d origin = Eigen::Vector3d::Zero();
};

struct IcpIteration {
  int iteration = 0;        // 1-based
  double max_dist = 0.0;    // m, the correspondence distance used in this iteration
  std::size_t pairs = 0;    // correspondences found
  double mse = 0.0;         // mean squared pair distance before the update, m^2
};

struct IcpResult {
  Transform T_target_source = Transform::Identity();
  bool converged = false;       // |ΔMSE| < epsilon before max_iterations
  int iterations = 0;
  std::size_t inliers = 0;      // correspondences in the last iteration
  double inlier_ratio = 0.0;    // inliers / source points
  double rmse = 0.0;            // m, over the last iteration's correspondences
  std::string failure;          // empty, or why the minimiser gave up (degenerate pairs, ...)
  std::vector<IcpIteration> trace;  // filled when IcpParams::trace is set
};

// Registers `source` (points in the source frame) onto `target`, starting from
// T_init = initial T_target_source. Throws InvalidArgument for out-of-range params.
IcpResult icp(const RegistrationTarget& target, std::span<const Point3f> source, const Transform& T_init,
              const IcpParams& params);

}  // namespace rescuemap
