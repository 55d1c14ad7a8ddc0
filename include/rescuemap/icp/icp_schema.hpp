#pragma once
// The schema of IcpParams (rescuemap/config/schema.hpp): the keys of a
// profile's icp: section, with unit, range and help. The loop's own settings
// (threads: set by the mapper from MapperParams::threads; trace) are not
// profile keys. IcpParams::validate() checks these ranges through the
// schema; the cross-field rules (min_dist <= max_dist, a floor when shrink < 1)
// and max_dist > 0 for the loop itself (0 = adaptive is the mapper's) stay there.

#include "rescuemap/config/schema.hpp"
#include "rescuemap/icp/icp_params.hpp"

namespace rescuemap {

// GICP's per-point covariances (covariances.hpp); threads is the caller's.
inline const config::Schema<CovarianceParams>& covariance_schema() {
  using config::Range;
  using P = CovarianceParams;
  static const config::Schema<CovarianceParams> s = [] {
    config::Schema<CovarianceParams> x;
    x.integer("k", &P::k, "", Range::closed(3, 1000), "neighbours of each point, itself included (Open3D: 20)")
        .num("epsilon", &P::epsilon, "", Range::closed(1e-9, 1),
             "eigenvalue along the normal relative to 1 in the plane (Segal et al. 2009: 1e-3)")
        .num("max_dist", &P::max_dist, "m", Range::closed(0, 1e6), "neighbours farther away are ignored; 0 = unbounded");
    return x;
  }();
  return s;
}

inline const config::Schema<IcpParams>& icp_schema() {
  using config::Range;
  using P = IcpParams;
  static const config::Schema<IcpParams> s = [] {
    config::Schema<IcpParams> x;
    x.enumeration("minimizer", &P::minimizer,
                  {MinimizerKind::kSvd, MinimizerKind::kHornOrthonormal, MinimizerKind::kHornQuaternion,
                   MinimizerKind::kDualQuaternion, MinimizerKind::kPointToPlane, MinimizerKind::kGicp,
                   MinimizerKind::kVgicp},
                  minimizer_name, minimizer_from_name,
                  "closed-form step: Arun 1987, Horn 1988, Horn 1987, Walker 1991, point-to-plane, GICP, "
                  "voxelised GICP (Koide 2021)")
        .num("max_dist", &P::max_dist, "m", Range::closed(0, 1e6),
             "correspondence distance of the first iteration (thesis fMaxDist); 0 = adaptive (mapper: section adaptive)")
        .num("shrink", &P::shrink, "", Range::open_closed(0, 1),
             "factor on max_dist after each iteration; 1 = fixed distance")
        .num("min_dist", &P::min_dist, "m", Range::closed(0, 1e6),
             "lower bound of the shrinking distance (at most max_dist; > 0 when shrink < 1)")
        .integer("max_iterations", &P::max_iterations, "", Range::closed(1, 100000), "thesis iErrorThreshold")
        .num("epsilon", &P::epsilon, "m^2", Range::closed(0, 1e6),
             "absolute rule: stop when the change of the MSE falls below; 0 = off")
        .num("relative_mse", &P::relative_mse, "", Range::closed(0, 1),
             "stop when |dMSE| < relative_mse x MSE (scale-free); 0 = off")
        .num("rotation_eps", &P::rotation_eps, "rad", Range::closed(0, 1),
             "stop when the last increment rotates less than this ...")
        .num("translation_eps", &P::translation_eps, "m", Range::closed(0, 1e6),
             "... and translates less than this; 0 = rotation_eps x RMS radius of the scan")
        .enumeration("kernel", &P::kernel, {RobustKernel::kNone, RobustKernel::kHuber, RobustKernel::kGemanMcClure},
                     robust_kernel_name, robust_kernel_from_name, "robust weights of the residuals")
        .num("kernel_scale", &P::kernel_scale, "m", Range::closed(1e-9, 1e6).or_special(0, "estimated"),
             "Huber threshold / Geman-McClure scale; 0 = estimated every iteration (Huber 1.345, "
             "Geman-McClure 3.85 x 1.4826 x median residual)")
        .num("vgicp_resolution", &P::vgicp_resolution, "m", Range::closed(1e-6, 1e6).or_special(0, "derived"),
             "VGICP's cube edge; 0 = the median distance of the target's points to their covariance.k-th "
             "neighbour (the mapper: of the first scan)")
        .nest("covariance.", &P::covariance, covariance_schema(),
              "GICP, VGICP: the per-point covariances of both clouds (Segal et al. 2009, eigenvalues (epsilon, 1, 1))");
    return x;
  }();
  return s;
}

}  // namespace rescuemap
