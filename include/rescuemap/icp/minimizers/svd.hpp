#pragma once
// Point-to-point minimiser: Arun, Huang \& Blostein 1987 (SVD of the cross-covariance, det fix for reflections).

#include "rescuemap/icp/minimizers/minimizer.hpp"

namespace rescuemap {

MinimizerResult minimize_svd(const PairStatistics& s);

}  // namespace rescuemap
