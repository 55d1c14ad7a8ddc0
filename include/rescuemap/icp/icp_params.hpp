#pragma once
// Parameters of the ICP loop, with the defaults in one place. The app layer maps
// YAML keys and CLI flags onto this struct; nothing else holds defaults.

#include <string>

namespace rescuemap {

enum class MinimizerKind {
  kSvd,              // Arun, Huang & Blostein 1987
  kHornOrthonormal,  // Horn, Hilden & Negahdaripour 1988
  kHornQuaternion,   // Horn 1987
  kDualQuaternion,   // Walker, Shao & Volz 1991 (the thesis's choice)
  kPointToPlane,     // linearised point-to-plane (Chen & Medioni 1992)
};

enum class RobustKernel { kNone, kHuber, kGemanMcClure };

struct IcpParams {
  MinimizerKind minimizer = MinimizerKind::kSvd;
  double max_dist = 0.25;        // m, correspondence distance of the first iteration (thesis fMaxDist)
  double shrink = 1.0;           // factor applied to max_dist after each iteration, (0, 1]; 1 = fixed
  double min_dist = 0.0;         // m, lower bound for the shrinking distance
  int max_iterations = 50;       // thesis iErrorThreshold
  double epsilon = 1e-8;         // m^2, stop when |ΔMSE| falls below
  RobustKernel kernel = RobustKernel::kNone;
  double kernel_scale = 0.05;    // m, Huber threshold / Geman-McClure scale
  int threads = 1;               // explicit; results identical for any count
  bool trace = false;            // record IcpResult::trace

  // Throws InvalidArgument naming the field and its allowed range.
  void validate() const;
};

// "svd", "ortho", "quat", "dualquat", "plane" <-> MinimizerKind.
MinimizerKind minimizer_from_name(const std::string& name);
std::string minimizer_name(MinimizerKind kind);
// "none", "huber", "geman-mcclure" <-> RobustKernel.
RobustKernel robust_kernel_from_name(const std::string& name);
std::string robust_kernel_name(RobustKernel kernel);

}  // namespace rescuemap
