#include "rescuemap/icp/icp.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <memory>
#include <string>

#include <Eigen/Geometry>

#include "rescuemap/core/error.hpp"
#include "rescuemap/core/parallel.hpp"
#include "rescuemap/icp/minimizers/minimizer.hpp"
#include "rescuemap/icp/minimizers/point_to_plane.hpp"
#include "rescuemap/icp/robust_kernel.hpp"

namespace rescuemap {

namespace {

// Pairs are reduced in fixed blocks merged in block order: the sums, and so the
// pose, are bit-identical for any thread count.
constexpr std::size_t kBlock = 2048;

struct BlockSums {
  PairStatistics pairs;
  PlaneStatistics plane;
  double sum_sq = 0.0;     // Σ ‖m − d‖² over the block's correspondences (unweighted)
  std::size_t found = 0;   // correspondences in the block
};

void check_inputs(const RegistrationTarget& target, std::span<const Point3f> source, const Transform& T_init,
                  const IcpParams& params) {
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
  if (!T_init.matrix().allFinite() || !target.origin.allFinite())
    throw InvalidArgument("icp: the initial transform or the target origin is not finite");
}

}  // namespace

IcpResult icp(const RegistrationTarget& target, std::span<const Point3f> source, const Transform& T_init,
              const IcpParams& params) {
  check_inputs(target, source, T_init, params);
  const bool plane = params.minimizer == MinimizerKind::kPointToPlane;
  const PointMinimizer point_solve = plane ? nullptr : point_minimizer(params.minimizer);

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

  IcpResult result;
  double prev_mse = std::numeric_limits<double>::infinity();
  double prev_dist = -1.0;
  for (int it = 1; it <= params.max_iterations; ++it) {
    const double dist = std::max(params.min_dist, params.max_dist * std::pow(params.shrink, it - 1));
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
    // (3) Reduce the pairs to sufficient statistics, block by block. The data
    // point is recomputed in double from the source (the float buffer only
    // serves the search).
    for_each_block(params.threads, n_blocks, [&](std::size_t b) {
      BlockSums s;
      s.pairs = PairStatistics(ref, ref);
      s.plane = PlaneStatistics(ref);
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
        if (plane) {
          const Eigen::Vector3d nrm = target.normals[nb.index].cast<double>();
          if (nrm.squaredNorm() < 0.5) continue;  // no normal estimated at this point
          const double w = robust_weight(params.kernel, (d - m).dot(nrm), params.kernel_scale);
          s.plane.add(m, d, nrm, w);
        } else {
          const double w =
              params.kernel == RobustKernel::kNone ? 1.0 : robust_weight(params.kernel, std::sqrt(sq), params.kernel_scale);
          s.pairs.add(m, d, w);
        }
      }
      blocks[b] = s;
    });
    PairStatistics pairs(ref, ref);
    PlaneStatistics plane_stats(ref);
    double sum_sq = 0.0;
    std::size_t found = 0;
    for (const BlockSums& s : blocks) {
      pairs.merge(s.pairs);
      plane_stats.merge(s.plane);
      sum_sq += s.sum_sq;
      found += s.found;
    }
    const double mse = found > 0 ? sum_sq / static_cast<double>(found) : 0.0;
    result.iterations = it;
    result.inliers = found;
    result.inlier_ratio = static_cast<double>(found) / static_cast<double>(n);
    result.rmse = std::sqrt(mse);
    if (params.trace) result.trace.push_back({it, dist, found, mse});

    // (4) Solve and update; stop on a degenerate system (keeping the last good pose).
    const MinimizerResult step = plane ? minimize_point_to_plane(plane_stats) : point_solve(pairs);
    if (!step.ok()) {
      result.failure = "iteration " + std::to_string(it) + ": " + step.failure;
      break;
    }
    T = step.T * T;
    // Re-orthonormalise against drift over many compositions.
    const Eigen::Quaterniond q(T.linear());
    T.linear() = q.normalized().toRotationMatrix();

    // (5) Converged once the distance schedule has reached its floor and the
    // MSE no longer changes.
    if (dist == prev_dist && std::abs(prev_mse - mse) < params.epsilon) {
      result.converged = true;
      break;
    }
    prev_mse = mse;
    prev_dist = dist;
  }
  T.translation() += target.origin;
  result.T_target_source = T;
  return result;
}

}  // namespace rescuemap
