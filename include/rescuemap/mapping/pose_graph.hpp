#pragma once
// Global relaxation over the scan graph: pose-graph optimisation by
// Gauss-Newton on SE(3) (as in Grisetti et al. 2010, "A tutorial on graph-based
// SLAM", with the right-multiplicative perturbation T·Exp(δ)). Every edge is a
// relative measurement Z = T_from_to; its residual is e = Log(Z⁻¹·T_from⁻¹·T_to)
// weighted by the edge's information. Node `fixed` anchors the gauge.
// Dense normal equations: meant for the < 500 scans of a rescue run.

#include <vector>

#include "rescuemap/mapping/scan_graph.hpp"

namespace rescuemap {

struct RelaxParams {
  int max_iterations = 20;   // [1, 1000]
  double epsilon = 1e-10;    // stop when the update norm falls below; [0, 1]
  int fixed = 0;             // node whose pose is held
  void validate() const;
};

struct RelaxResult {
  int iterations = 0;
  double initial_error = 0.0;  // Σ eᵀΩe before
  double final_error = 0.0;    // and after
  std::vector<Transform> poses;  // T_map_scan per node
};

// Does not modify the graph; the caller writes the poses back with set_pose().
RelaxResult relax_pose_graph(const ScanGraph& graph, const RelaxParams& params);

}  // namespace rescuemap
