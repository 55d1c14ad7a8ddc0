#pragma once
// Robust weights for iteratively reweighted least squares (IRLS): each ICP
// iteration weights a pair by w(r) = ρ'(r)/r of its current residual r (m), so
// the closed-form minimisers stay unchanged (Zhang 1997, "Parameter estimation
// techniques", §4.3; Holland & Welsch 1977).
//
// When the scale is estimated from the residuals (IcpParams::kernel_scale = 0),
// the kernel's parameter is a tuning constant times the robust σ̂ of the
// residuals, chosen for 95 % asymptotic efficiency at Gaussian residuals
// (Holland & Welsch 1977): Huber's k = 1.345 σ̂, Geman-McClure's c = 3.85 σ̂.
// The two differ because Geman-McClure redescends: with c = σ̂ its efficiency
// is 0.44 (it discards most of the inliers' information and follows the
// subset of pairs that already fit), 0.78 at 2 σ̂, 0.91 at 3 σ̂, 0.95 at
// 3.85 σ̂ (efficiency (E ψ')² / E ψ² of ψ(r) = r / (1 + r²/c²)² at N(0, 1),
// docs/icp.md "Robust kernels whose scale follows the data").

#include <cmath>

#include "rescuemap/icp/icp_params.hpp"

namespace rescuemap {

// Tuning constants: the kernel parameter is constant × σ̂ when the scale is estimated.
inline constexpr double kHuberTuning = 1.345;
inline constexpr double kGemanMcClureTuning = 3.85;

inline double robust_tuning(RobustKernel kernel) {
  switch (kernel) {
    case RobustKernel::kNone: return 1.0;
    case RobustKernel::kHuber: return kHuberTuning;
    case RobustKernel::kGemanMcClure: return kGemanMcClureTuning;
  }
  return 1.0;
}

// Huber: quadratic up to k, linear beyond: w = 1 for |r| <= k, k/|r| otherwise.
// Geman-McClure: ρ(r) = r²/2 / (1 + r²/c²): w = 1 / (1 + r²/c²)².
// `scale` is the kernel's parameter (k or c), in the unit of r.
inline double robust_weight(RobustKernel kernel, double r, double scale) {
  switch (kernel) {
    case RobustKernel::kNone: return 1.0;
    case RobustKernel::kHuber: {
      const double a = std::abs(r);
      return a <= scale ? 1.0 : scale / a;
    }
    case RobustKernel::kGemanMcClure: {
      const double u = 1.0 + (r * r) / (scale * scale);
      return 1.0 / (u * u);
    }
  }
  return 1.0;
}

}  // namespace rescuemap
