#pragma once
// Robust weights for iteratively reweighted least squares (IRLS): each ICP
// iteration weights a pair by w(r) = ρ'(r)/r of its current residual r (m), so
// the closed-form minimisers stay unchanged (Zhang 1997, "Parameter estimation
// techniques", §4.3; Holland & Welsch 1977).

#include <cmath>

#include "rescuemap/icp/icp_params.hpp"

namespace rescuemap {

// Huber: quadratic up to k, linear beyond: w = 1 for |r| <= k, k/|r| otherwise.
// Geman-McClure: ρ(r) = r²/2 / (1 + r²/s²): w = 1 / (1 + r²/s²)².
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
