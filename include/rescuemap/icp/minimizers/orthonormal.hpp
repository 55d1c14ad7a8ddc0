#pragma once
// Point-to-point minimiser: Horn, Hilden \& Negahdaripour 1988 (R = M (MᵀM)^-1/2, rank-2 case handled).

#include "rescuemap/icp/minimizers/minimizer.hpp"

namespace rescuemap {

MinimizerResult minimize_orthonormal(const PairStatistics& s);

}  // namespace rescuemap
