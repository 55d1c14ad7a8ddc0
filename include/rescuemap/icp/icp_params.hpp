#pragma once
// Parameters of the ICP loop, with the defaults in one place. The app layer maps
// YAML keys and CLI flags onto this struct; nothing else holds defaults.

#include <algorithm>
#include <string>

#include "rescuemap/icp/covariances.hpp"

namespace rescuemap {

enum class MinimizerKind {
  kSvd,              // Arun, Huang & Blostein 1987
  kHornOrthonormal,  // Horn, Hilden & Negahdaripour 1988
  kHornQuaternion,   // Horn 1987
  kDualQuaternion,   // Walker, Shao & Volz 1991 (the thesis's choice)
  kPointToPlane,     // linearised point-to-plane (Chen & Medioni 1992)
  kGicp,             // Generalized-ICP, plane-to-plane (Segal, Haehnel & Thrun 2009)
  kVgicp,            // GICP against voxel distributions (Koide et al. 2021; voxel_gaussians.hpp)
};

// GICP and VGICP: the minimisers that need per-point covariances of both clouds.
inline bool uses_covariances(MinimizerKind kind) {
  return kind == MinimizerKind::kGicp || kind == MinimizerKind::kVgicp;
}

enum class RobustKernel { kNone, kHuber, kGemanMcClure };

struct IcpParams {
  MinimizerKind minimizer = MinimizerKind::kSvd;
  double max_dist = 0.25;        // m, correspondence distance of the first iteration (thesis fMaxDist)
  double shrink = 1.0;           // factor applied to max_dist after each iteration, (0, 1]; 1 = fixed
  double min_dist = 0.0;         // m, lower bound for the shrinking distance
  int max_iterations = 50;       // thesis iErrorThreshold
  // Stopping rules, tested once the distance schedule has reached its floor;
  // the first one met stops the loop (IcpResult::stop says which). The two
  // defaults are unit-free, so the same values serve a mm-scale bunny and a
  // metre-scale outdoor scan (docs/icp.md, "Convergence").
  double relative_mse = 1e-6;    // stop when |ΔMSE| < relative_mse · MSE (Open3D's relative_rmse); 0 = off
  double rotation_eps = 1e-6;    // rad, stop when the last increment rotates less than this ...
  double translation_eps = 0.0;  // m, ... and translates less than this; 0 = rotation_eps · RMS radius of the source
  double epsilon = 0.0;          // m^2, absolute rule: stop when |ΔMSE| < epsilon (the thesis's); 0 = off
  RobustKernel kernel = RobustKernel::kNone;
  // m, Huber threshold / Geman-McClure scale; 0 = estimated every iteration from
  // the residuals: a tuning constant (Huber 1.345, Geman-McClure 3.85, for 95 %
  // Gaussian efficiency, robust_kernel.hpp) times σ̂ = 1.4826 · median |r| (the
  // MAD of Hampel 1974 about zero).
  double kernel_scale = 0.0;
  CovarianceParams covariance;   // GICP, VGICP: per-point covariances of both clouds
  // m, VGICP's cube edge; 0 = derived from the target: the median distance of its points
  // to their covariance.k-th neighbour (the scale the covariances describe)
  double vgicp_resolution = 0.0;
  int threads = 1;               // explicit; results identical for any count
  bool trace = false;            // record IcpResult::trace

  // Throws InvalidArgument naming the field and its allowed range.
  void validate() const;
};

// The correspondence distance a registration with these settings ends at (m): the floor
// of a shrinking schedule (min_dist, at least 1e-6), or the fixed max_dist.
inline double final_distance(const IcpParams& p) { return p.shrink < 1.0 ? std::max(p.min_dist, 1e-6) : p.max_dist; }

// "svd", "ortho", "quat", "dualquat", "plane", "gicp", "vgicp" <-> MinimizerKind.
MinimizerKind minimizer_from_name(const std::string& name);
std::string minimizer_name(MinimizerKind kind);
// "none", "huber", "geman-mcclure" <-> RobustKernel.
RobustKernel robust_kernel_from_name(const std::string& name);
std::string robust_kernel_name(RobustKernel kernel);

}  // namespace rescuemap
