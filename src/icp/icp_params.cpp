#include "rescuemap/icp/icp_params.hpp"

#include <array>
#include <cmath>
#include <utility>

#include "rescuemap/core/error.hpp"
#include "rescuemap/icp/icp_schema.hpp"

namespace rescuemap {

namespace {
constexpr std::array<std::pair<MinimizerKind, const char*>, 7> kNames{{
    {MinimizerKind::kSvd, "svd"},
    {MinimizerKind::kHornOrthonormal, "ortho"},
    {MinimizerKind::kHornQuaternion, "quat"},
    {MinimizerKind::kDualQuaternion, "dualquat"},
    {MinimizerKind::kPointToPlane, "plane"},
    {MinimizerKind::kGicp, "gicp"},
    {MinimizerKind::kVgicp, "vgicp"},
}};
}  // namespace

void IcpParams::validate() const {
  config::check(icp_schema(), *this);  // the ranges of every profile key (icp_schema.hpp)
  // The schema admits max_dist = 0 because the mapper reads it as "adaptive" and fills
  // in a distance before every registration; the loop itself needs one.
  if (!(max_dist > 0.0))
    throw InvalidArgument("max_dist = " + config::short_number(max_dist) +
                          " is out of range (0, 1e6] (m) for the ICP loop (0 = adaptive is the mapper's)");
  // Cross-field rules.
  require_in_range("min_dist", min_dist, 0.0, max_dist);
  // A shrinking distance needs a floor: without one it would reach zero and
  // leave no correspondences; convergence is only tested once the floor is reached.
  if (shrink < 1.0 && !(min_dist > 0.0))
    throw InvalidArgument("min_dist = 0 is out of range (0, max_dist] when shrink < 1 (a shrinking distance needs a floor)");
  // The covariances (their keys are checked through the schema too; threads is not a key) and the
  // thread count (the mapper's).
  covariance.validate();
  require_in_range("threads", threads, 1, 1024);
}

MinimizerKind minimizer_from_name(const std::string& name) {
  for (const auto& [kind, n] : kNames)
    if (name == n) return kind;
  throw InvalidArgument("minimizer '" + name + "' is unknown (allowed: svd, ortho, quat, dualquat, plane, gicp, vgicp)");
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
