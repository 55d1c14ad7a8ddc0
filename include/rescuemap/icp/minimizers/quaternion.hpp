#pragma once
// Point-to-point minimiser: Horn 1987 (unit quaternion: eigenvector of the largest eigenvalue of the 4x4 N).

#include "rescuemap/icp/minimizers/minimizer.hpp"

namespace rescuemap {

MinimizerResult minimize_quaternion(const PairStatistics& s);

}  // namespace rescuemap
