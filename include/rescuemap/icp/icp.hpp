#pragma once
// Point-to-point / point-to-plane / GICP (Besl & McKay 1992; Chen & Medioni
// 1992; Segal et al. 2009), SYSTEM.md §4.
//
// Loop: (1) for every source point, transformed by the current estimate, find
// the closest target point within the current maximum distance; (2) solve the
// minimiser on those pairs (closed form, or one Gauss-Newton step for the
// linearised ones); (3) update the estimate; (4) stop when a stopping rule of
// IcpParams is met (relative MSE change, increment size, absolute MSE change)
// or after max_iterations.

#include <cstddef>
#include <span>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "rescuemap/core/point_cloud.hpp"
#include "rescuemap/core/transform.hpp"
#include "rescuemap/icp/covariances.hpp"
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
  // GICP, VGICP: one covariance per point (estimate_covariances over `points`),
  // so a caller that registers many sources onto one target computes them
  // once; empty = icp() estimates them on every call.
  std::span<const Covariance3f> covariances;
  Eigen::Vector3d origin = Eigen::Vector3d::Zero();
  // m, > 0 for a target of voxel distributions (VoxelGaussians::target(), VGICP): the
  // loop's correspondence distance is at least this (a cube's mean can lie up to half a
  // diagonal off the surface point a source point sees); 0 for a target of points.
  double min_match_dist = 0.0;
};

struct IcpIteration {
  int iteration = 0;        // 1-based
  double max_dist = 0.0;    // m, the correspondence distance used in this iteration
  std::size_t pairs = 0;    // correspondences found
  double mse = 0.0;         // mean squared pair distance before the update, m^2
  double kernel_scale = 0.0;  // m, the kernel parameter used (tuning x estimated σ̂, or fixed); 0 without a kernel
};

// Why the loop ended.
enum class IcpStop {
  kMaxIterations,  // ran max_iterations without meeting a stopping rule (not converged)
  kRelativeMse,    // |ΔMSE| < relative_mse · MSE (against the last iteration or, a cycle, one of the two before)
  kIncrement,      // the last increment was below rotation_eps and translation_eps
  kAbsoluteMse,    // |ΔMSE| < epsilon
  kFailure,        // the minimiser gave up (see IcpResult::failure)
};
// "max-iterations", "relative-mse", "increment", "absolute-mse", "failure".
std::string icp_stop_name(IcpStop stop);

struct IcpResult {
  Transform T_target_source = Transform::Identity();
  bool converged = false;       // a stopping rule was met before max_iterations ran out
  IcpStop stop = IcpStop::kMaxIterations;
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
// Same with the source's covariances given (GICP; one per source point, from
// estimate_covariances), e.g. cached by a caller that registers it repeatedly.
IcpResult icp(const RegistrationTarget& target, std::span<const Point3f> source,
              std::span<const Covariance3f> source_covariances, const Transform& T_init, const IcpParams& params);

}  // namespace rescuemap
