#pragma once
// Explicit loop closing heuristic (ELCH; Sprickerhof, Nüchter, Lingemann,
// Hertzberg 2009, "An explicit loop closing technique for 6D SLAM", ECMR):
// before a global relaxation, the error a loop edge reveals is distributed over
// the scans of the loop, so the relaxation starts inside its basin even when the
// drift is metres and tens of degrees.
//
// The loop edge says scan `last` belongs at T_map_last_new; it sits at
// T_map_last_old. The correction C = T_map_last_new · T_map_last_old⁻¹ (map
// frame) is written as a rotation ΔR about the loop's first scan's position p
// followed by a shift d:  C·x = ΔR (x − p) + p + d.  Scan k of the loop gets the
// fraction f_k ∈ [0, 1] of it,
//
//   C_k·x = ΔR^{f_k} (x − p) + p + f_k·d,    T_map_k ← C_k · T_map_k,
//
// with f_k the share of the loop's uncertainty accumulated up to k (ELCH weighs
// by the graph's uncertainty; here by the caller's weights, e.g. the drift model's
// step variances), so f_first = 0 and f_last = 1. Scans after `last` get all of C.

#include <span>
#include <vector>

#include "rescuemap/core/transform.hpp"

namespace rescuemap {

// poses: every scan's T_map_scan, modified in place. loop = the scan indices of
// the loop in order (first = the old scan the loop edge starts from, last = the
// scan whose pose the edge corrects); step_weights[k] > 0 for k >= 1 is the weight of
// the step loop[k-1] → loop[k] (weights.size() == loop.size()). `after` are the scans
// that follow `last` and move rigidly with it. Throws InvalidArgument on bad indices.
void distribute_loop_error(std::span<Transform> poses, std::span<const int> loop,
                           std::span<const double> step_weights, const Transform& T_map_last_new,
                           std::span<const int> after = {});

}  // namespace rescuemap
