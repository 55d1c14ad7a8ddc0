#include "rescuemap/icp/icp_params.hpp"

#include <array>
#include <cmath>
#include <utility>

#include "rescuemap/core/error.hpp"

namespace rescuemap {

namespace {
constexpr std::array<std::pair<MinimizerKind, const char*>, 6> kNames{{
    {MinimizerKind::kSvd, "svd"},
    {MinimizerKind::kHornOrthonormal, "ortho"},
    {MinimizerKind::kHornQuaternion, "quat"},
    {MinimizerKind::kDualQuaternion, "dualquat"},
    {MinimizerKind::kPointToPlane, "plane"},
    {MinimizerKind::kGicp, "gicp"},
}};
}  // namespace

void IcpParams::validate() const {
  require_in_range("max_dist", max_dist, 1e-9, 1e6);
  require_in_range("shrink", shrink, 1e-9, 1.0);
  require_in_range("min_dist", min_dist, 0.0, max_dist);
  // A shrinking distance needs a floor: without one it would reach zero and
  // leave no correspondences; convergence is only tested once the floor is reached.
  if (shrink < 1.0 && !(min_dist > 0.0))
    throw InvalidArgument("min_dist = 0 is out of range (0, max_dist] when shrink < 1 (a shrinking distance needs a floor)");
  require_in_range("max_iterations", max_iterations, 1, 100000);
  require_in_range("relative_mse", relative_mse, 0.0, 1.0);
  require_in_range("rotation_eps", rotation_eps, 0.0, 1.0);
  require_in_range("translation_eps", translation_eps, 0.0, 1e6);
  require_in_range("epsilon", epsilon, 0.0, 1e6);
  if (kernel_scale != 0.0) require_in_range("kernel_scale", kernel_scale, 1e-9, 1e6);  // 0 = estimated
  covariance.validate();
  require_in_range("threads", threads, 1, 1024);
}

MinimizerKind minimizer_from_name(const std::string& name) {
  for (const auto& [kind, n] : kNames)
    if (name == n) return kind;
  throw InvalidArgument("minimizer '" + name + "' is unknown (allowed: svd, ortho, quat, dualquat, plane, gicp)");
}

std::string minimizer_name(MinimizerKind kind) {
  for (const auto& [k, n] : kNames)
    if (k == kind) return n;
  return "unknown";
}

RobustKernel robust_kernel_from_name(const std::string& name) {
  if (name == "none") return RobustKernel::kNone;
  if (name == "huber") return RobustKernel::kHuber;
  if (name == "geman-mcclure") return RobustKernel::kGemanMcClure;
  throw InvalidArgument("robust kernel '" + name + "' is unknown (allowed: none, huber, geman-mcclure)");
}

std::string robust_kernel_name(RobustKernel kernel) {
  switch (kernel) {
    case RobustKernel::kNone: return "none";
    case RobustKernel::kHuber: return "huber";
    case RobustKernel::kGemanMcClure: return "geman-mcclure";
  }
  return "unknown";
}

}  // namespace rescuemap
