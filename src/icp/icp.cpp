#include "rescuemap/icp/icp.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <memory>
#include <string>

#include <Eigen/Geometry>

#include "rescuemap/core/error.hpp"
#include "rescuemap/core/parallel.hpp"
#include "rescuemap/core/rotation.hpp"
#include "rescuemap/icp/minimizers/gicp.hpp"
#include "rescuemap/icp/minimizers/minimizer.hpp"
#include "rescuemap/icp/minimizers/point_to_plane.hpp"
#include "rescuemap/icp/robust_kernel.hpp"
#include "rescuemap/icp/voxel_gaussians.hpp"

namespace rescuemap {

namespace {

// Pairs are reduced in fixed blocks merged in block order: the sums, and so the
// pose, are bit-identical for any thread count.
constexpr std::size_t kBlock = 2048;

struct BlockSums {
  PairStatistics pairs;
  PlaneStatistics plane;
  GicpStatistics gicp;
  double sum_sq = 0.0;     // Σ ‖m − d‖² over the block's correspondences (unweighted)
  std::size_t found = 0;   // correspondences in the block
};

void check_inputs(const RegistrationTarget& target, std::span<const Point3f> source,
                  std::span<const Covariance3f> source_covariances, const Transform& T_init, const IcpParams& params) {
  params.validate();
  if (target.index == nullptr) throw InvalidArgument("icp: RegistrationTarget::index is null");
  if (target.points.empty()) throw InvalidArgument("icp: the target has no points");
  if (target.index->size() != target.points.size())
    throw InvalidArgument("icp: the target index has " + std::to_string(target.index->size()) +
                          " points but RegistrationTarget::points has " + std::to_string(target.points.size()));
  if (source.empty()) throw InvalidArgument("icp: the source has no points");
  if (params.minimizer == MinimizerKind::kPointToPlane && target.normals.size() != target.points.size())
    throw InvalidArgument("icp: the point-to-plane minimiser needs one target normal per point (" +
                          std::to_string(target.normals.size()) + " normals for " +
                          std::to_string(target.points.size()) + " points; see estimate_normals())");
  if (uses_covariances(params.minimizer)) {
    if (!target.covariances.empty() && target.covariances.size() != target.points.size())
      throw InvalidArgument("icp: RegistrationTarget::covariances has " + std::to_string(target.covariances.size()) +
                            " entries for " + std::to_string(target.points.size()) +
                            " points (one per point, or none to estimate them)");
    if (source_covariances.size() != source.size())
      throw InvalidArgument("icp: " + std::to_string(source_covariances.size()) + " source covariances for " +
                            std::to_string(source.size()) + " source points");
  }
  if (!T_init.matrix().allFinite() || !target.origin.allFinite())
    throw InvalidArgument("icp: the initial transform or the target origin is not finite");
}

// The robust scale of one iteration: σ̂ = 1.4826 · median |r| (the MAD about
// zero, Hampel 1974; consistent with σ for Gaussian residuals). Residuals of
// the minimiser being solved (see `residual` in icp()), so the scale shrinks with the
// alignment and needs no unit. Floored at 1e-6 of the correspondence distance
// (noise-free data). The kernel's parameter is robust_tuning() × σ̂.
double estimate_kernel_scale(const std::vector<double>& resid, double dist) {
  std::vector<double> r;
  r.reserve(resid.size());
  for (double v : resid)
    if (v >= 0.0) r.push_back(v);
  if (r.empty()) return dist;
  auto mid = r.begin() + static_cast<std::ptrdiff_t>(r.size() / 2);
  std::nth_element(r.begin(), mid, r.end());
  return std::max(1.4826 * *mid, 1e-6 * dist);
}

}  // namespace

std::string icp_stop_name(IcpStop stop) {
  switch (stop) {
    case IcpStop::kMaxIterations: return "max-iterations";
    case IcpStop::kRelativeMse: return "relative-mse";
    case IcpStop::kIncrement: return "increment";
    case IcpStop::kAbsoluteMse: return "absolute-mse";
    case IcpStop::kFailure: return "failure";
  }
  return "unknown";
}

IcpResult icp(const RegistrationTarget& target, std::span<const Point3f> source, const Transform& T_init,
              const IcpParams& params) {
  if (!uses_covariances(params.minimizer)) return icp(target, source, {}, T_init, params);
  params.validate();
  CovarianceParams cp = params.covariance;
  cp.threads = params.threads;
  const std::vector<Covariance3f> covs = estimate_covariances(source, cp);
  return icp(target, source, covs, T_init, params);
}

IcpResult icp(const RegistrationTarget& target, std::span<const Point3f> source,
              std::span<const Covariance3f> source_covariances, const Transform& T_init, const IcpParams& params) {
  check_inputs(target, source, source_covariances, T_init, params);
  const bool plane = params.minimizer == MinimizerKind::kPointToPlane;
  // VGICP is GICP's loop and step against the cubes' distributions (voxel_gaussians.hpp).
  const bool gicp = uses_covariances(params.minimizer);
  const PointMinimizer point_solve = plane || gicp ? nullptr : point_minimizer(params.minimizer);
  // Target covariances: the caller's cache, or estimated here once per call.
  std::vector<Covariance3f> own_target_covs;
  std::span<const Covariance3f> target_covs = target.covariances;
  if (gicp && target_covs.empty()) {
    CovarianceParams cp = params.covariance;
    cp.threads = params.threads;
    // On a tree of their own (knn_tree_params, estimate_covariances): the target's index is
    // tuned for the loop's 1-NN; the extra build costs less than its k-NN saves.
    own_target_covs = estimate_covariances(target.points, cp);
    target_covs = own_target_covs;
  }
  // VGICP onto a target of points: its cubes are built here, once per call (a caller
  // that registers many sources onto one target keeps a VoxelGaussians instead).
  if (params.minimizer == MinimizerKind::kVgicp && target.min_match_dist == 0.0) {
    VoxelGaussians cubes(vgicp_resolution(params, target.points, *target.index));
    cubes.add(target.points, target_covs);
    RegistrationTarget t = cubes.target();
    t.origin = target.origin;
    return icp(t, source, source_covariances, T_init, params);
  }
  const bool weighted = params.kernel != RobustKernel::kNone;
  const bool adaptive_scale = weighted && params.kernel_scale == 0.0;

  // Register in the target's local frame (points relative to `origin`), so a
  // map kilometres from its frame origin keeps float precision in the search
  // and small numbers in the sums: T_local_source = Translation(−origin)·T_init.
  Transform T = T_init;
  T.translation() -= target.origin;

  const std::size_t n = source.size();
  const std::size_t n_blocks = (n + kBlock - 1) / kBlock;
  // Reference point of the statistics (and centre of rotation of the
  // linearised step): the target centroid, fixed for the whole run.
  Eigen::Vector3d ref = Eigen::Vector3d::Zero();
  for (const Point3f& p : target.points) ref += p.cast<double>();
  ref /= static_cast<double>(target.points.size());

  std::vector<Point3f> moved(n);
  std::vector<Neighbor> nn(n);
  std::vector<std::uint32_t> hints(n, Neighbor::kNone);
  std::vector<BlockSums> blocks(n_blocks);
  std::vector<double> resid(weighted ? n : 0);  // |r| of each pair for the kernel, −1 where none
  // Increment rule: the translation tolerance defaults to the displacement the
  // rotation tolerance causes at the source's RMS radius (unit-free).
  Eigen::Vector3d src_centroid = Eigen::Vector3d::Zero();
  for (const Point3f& p : source) src_centroid += p.cast<double>();
  src_centroid /= static_cast<double>(n);
  double translation_tol = params.translation_eps;
  if (translation_tol == 0.0) {
    double sq = 0.0;
    for (const Point3f& p : source) sq += (p.cast<double>() - src_centroid).squaredNorm();
    translation_tol = params.rotation_eps * std::sqrt(sq / static_cast<double>(n));
  }

  IcpResult result;
  double prev_mse = std::numeric_limits<double>::infinity();
  double prev_dist = -1.0;
  // MSEs of the two iterations before the last, at the current distance (∞ = none yet).
  double older_mse[2] = {std::numeric_limits<double>::infinity(), std::numeric_limits<double>::infinity()};
  for (int it = 1; it <= params.max_iterations; ++it) {
    const double dist = std::max({params.min_dist, params.max_dist * std::pow(params.shrink, it - 1),
                                  target.min_match_dist});
    const Eigen::Matrix3d R = T.linear();
    const Eigen::Vector3d t = T.translation();

    // (1) Move the source by the current estimate, into the float query buffer.
    for_each_block(params.threads, n_blocks, [&](std::size_t b) {
      const std::size_t end = std::min(n, (b + 1) * kBlock);
      for (std::size_t i = b * kBlock; i < end; ++i) moved[i] = (R * source[i].cast<double>() + t).cast<float>();
    });
    // (2) Closest target point within the current distance.
    // Warm-started from the last iteration's correspondences (Nüchter et al.
    // 2007, cached kd-tree) where the backend uses hints; exact either way.
    target.index->nearest_batch_hinted(moved, hints, static_cast<float>(dist), nn, params.threads);
    // Residual of pair i for the kernel and the scale estimate: the residual of
    // the cost being minimised, so the kernel weighs what the minimiser fits.
    // Point-to-plane: the distance along the target normal. GICP: the
    // Mahalanobis distance of the pair (Open3D robustifies the
    // whitened GICP residual likewise), in metres: sqrt(2ε · eᵀΩe), which for two
    // coplanar patches (C = U diag(ε, 1, 1) Uᵀ on both sides) is the distance
    // along their normal plus ε of the tangential offset. The Euclidean
    // distance there would weigh pairs by how the two scans happen to sample
    // the surface, not by how well they fit it: on 3dtk_dat it let
    // Geman-McClure drift 3.7° (docs/icp.md). Point-to-point: ‖d − m‖.
    auto residual = [&](std::size_t i, const Eigen::Vector3d& d, const Eigen::Vector3d& m) {
      if (plane) {
        const Eigen::Vector3d nrm = target.normals[nn[i].index].cast<double>();
        return nrm.squaredNorm() < 0.5 ? -1.0 : std::abs((d - m).dot(nrm));
      }
      if (gicp) {
        const Eigen::Matrix3d info = gicp_information(target_covs[nn[i].index].cast<double>(),
                                                      source_covariances[i].cast<double>(), R);
        const Eigen::Vector3d e = d - m;
        return std::sqrt(std::max(0.0, 2.0 * params.covariance.epsilon * e.dot(info * e)));
      }
      return (d - m).norm();
    };
    double scale = params.kernel_scale;
    if (adaptive_scale) {
      for_each_block(params.threads, n_blocks, [&](std::size_t b) {
        const std::size_t end = std::min(n, (b + 1) * kBlock);
        for (std::size_t i = b * kBlock; i < end; ++i) {
          if (!nn[i].found()) {
            resid[i] = -1.0;
            continue;
          }
          resid[i] = residual(i, R * source[i].cast<double>() + t, target.points[nn[i].index].cast<double>());
        }
      });
      scale = robust_tuning(params.kernel) * estimate_kernel_scale(resid, dist);
    }
    // (3) Reduce the pairs to sufficient statistics, block by block. The data
    // point is recomputed in double from the source (the float buffer only
    // serves the search).
    for_each_block(params.threads, n_blocks, [&](std::size_t b) {
      BlockSums s;
      s.pairs = PairStatistics(ref, ref);
      s.plane = PlaneStatistics(ref);
      s.gicp = GicpStatistics(ref);
      const std::size_t end = std::min(n, (b + 1) * kBlock);
      for (std::size_t i = b * kBlock; i < end; ++i) {
        const Neighbor& nb = nn[i];
        hints[i] = nb.index;
        if (!nb.found()) continue;
        const Eigen::Vector3d d = R * source[i].cast<double>() + t;
        const Eigen::Vector3d m = target.points[nb.index].cast<double>();
        const double sq = (m - d).squaredNorm();
        ++s.found;
        s.sum_sq += sq;
        double w = 1.0;
        if (weighted) {
          const double r = adaptive_scale ? resid[i] : residual(i, d, m);
          if (r < 0.0) continue;  // no normal estimated at this point
          w = robust_weight(params.kernel, r, scale);
        }
        if (plane) {
          const Eigen::Vector3d nrm = target.normals[nb.index].cast<double>();
          if (nrm.squaredNorm() < 0.5) continue;  // no normal estimated at this point
          s.plane.add(m, d, nrm, w);
        } else if (gicp) {
          const Eigen::Matrix3d info = gicp_information(target_covs[nb.index].cast<double>(),
                                                        source_covariances[i].cast<double>(), R);
          s.gicp.add(m, d, info, w);
        } else {
          s.pairs.add(m, d, w);
        }
      }
      blocks[b] = s;
    });
    PairStatistics pairs(ref, ref);
    PlaneStatistics plane_stats(ref);
    GicpStatistics gicp_stats(ref);
    double sum_sq = 0.0;
    std::size_t found = 0;
    for (const BlockSums& s : blocks) {
      pairs.merge(s.pairs);
      plane_stats.merge(s.plane);
      gicp_stats.merge(s.gicp);
      sum_sq += s.sum_sq;
      found += s.found;
    }
    const double mse = found > 0 ? sum_sq / static_cast<double>(found) : 0.0;
    result.iterations = it;
    result.inliers = found;
    result.inlier_ratio = static_cast<double>(found) / static_cast<double>(n);
    result.rmse = std::sqrt(mse);
    if (params.trace) result.trace.push_back({it, dist, found, mse, weighted ? scale : 0.0});

    // (4) Solve and update; stop on a degenerate system (keeping the last good pose).
    const MinimizerResult step =
        plane ? minimize_point_to_plane(plane_stats) : gicp ? minimize_gicp(gicp_stats) : point_solve(pairs);
    if (!step.ok()) {
      result.failure = "iteration " + std::to_string(it) + ": " + step.failure;
      result.stop = IcpStop::kFailure;
      break;
    }
    // Size of the increment: its rotation angle, and how far it moves the
    // source centroid (independent of where the frame origin is).
    const Eigen::Vector3d c_moved = T * src_centroid;
    const double step_rot = rotation_angle(step.T);
    const double step_trans = (step.T * c_moved - c_moved).norm();
    T = step.T * T;
    // Re-orthonormalise against drift over many compositions.
    const Eigen::Quaterniond q(T.linear());
    T.linear() = q.normalized().toRotationMatrix();

    // (5) Stopping rules, once the distance schedule has reached its floor.
    if (dist == prev_dist) {
      const double dmse = std::abs(prev_mse - mse);
      // Relative rule, also against the two iterations before the last: near
      // convergence a pair at the edge of the correspondence distance can enter
      // and leave in turn, a cycle of period 2 or 3 whose MSE repeats exactly
      // but never settles (measured: hannover1 010→009, point-to-plane with
      // Geman-McClure, three MSEs 5e-4 apart for 90 iterations). A repeated
      // MSE means no progress over those iterations, so the loop stops there.
      const double dmse_cycle = std::min(std::abs(older_mse[0] - mse), std::abs(older_mse[1] - mse));
      if (params.relative_mse > 0.0 && std::min(dmse, dmse_cycle) < params.relative_mse * mse) {
        result.stop = IcpStop::kRelativeMse;
      } else if (params.rotation_eps > 0.0 && step_rot < params.rotation_eps && step_trans < translation_tol) {
        result.stop = IcpStop::kIncrement;
      } else if (params.epsilon > 0.0 && dmse < params.epsilon) {
        result.stop = IcpStop::kAbsoluteMse;
      }
      if (result.stop != IcpStop::kMaxIterations) {
        result.converged = true;
        break;
      }
    }
    if (dist == prev_dist) {
      older_mse[1] = older_mse[0];
      older_mse[0] = prev_mse;
    } else {
      older_mse[0] = older_mse[1] = std::numeric_limits<double>::infinity();
    }
    prev_mse = mse;
    prev_dist = dist;
  }
  T.translation() += target.origin;
  result.T_target_source = T;
  return result;
}

}  // namespace rescuemap
