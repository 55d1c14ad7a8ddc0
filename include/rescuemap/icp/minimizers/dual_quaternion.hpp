#pragma once
// Point-to-point minimiser: Walker, Shao \& Volz 1991 (dual quaternion, rotation and translation together).

#include "rescuemap/icp/minimizers/minimizer.hpp"

namespace rescuemap {

MinimizerResult minimize_dual_quaternion(const PairStatistics& s);

}  // namespace rescuemap
