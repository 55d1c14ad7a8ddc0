#pragma once
// Global relaxation over the scan graph (SYSTEM.md "global consistency"; 3DTK's
// slam6D does the same job with LUM, Borrmann et al. 2008, "Globally consistent
// 3D mapping with scan matching", RAS 56(2)).
//
// Pose-graph optimisation by Levenberg-Marquardt on SE(3) (Grisetti et al. 2010,
// "A tutorial on graph-based SLAM"). Every edge is a relative measurement
// Z = T_from_to with a 6x6 information matrix Ω (ScanEdge::information_matrix,
// ordered (rotation, translation), in the "to" scan's frame). Its residual is
//
//   E = Z⁻¹ · T_from⁻¹ · T_to,   e = (Log_SO3(R_E), t_E)   (e = 0 when consistent),
//
// and the poses minimise Σ eᵀ Ω e. Poses are perturbed on the right,
// T ← (R·Exp(ω), t + R·v), so e ≈ e₀ + (ω, v)_to for a small update of the "to"
// node; the Jacobians are analytic (edge_jacobians(), checked against central
// differences of the exact residual in the tests). The normal equations are sparse
// (one 6x6 block per node and per edge) and solved by Eigen's SimplicialLDLT.
// Node `fixed` is held: it anchors the gauge, so the map frame does not drift.
//
// ICP edges get Ω from the point pairs as in LUM: for the matched source points p_k
// (scan frame) Ω = (1/σ²) Σ_k J_kᵀ J_k with J_k = [−[p_k]×, I], σ the ICP RMSE
// (icp_information() below), so a scan seen from many well-spread points is stiff
// in the directions they constrain and soft in the others (a corridor's axis).

#include <span>
#include <vector>

#include <Eigen/Core>

#include "rescuemap/core/point_cloud.hpp"
#include "rescuemap/mapping/scan_graph.hpp"

namespace rescuemap {

struct RelaxParams {
  int max_iterations = 50;   // LM iterations; [1, 10000]
  double epsilon = 1e-10;    // stop when the update norm (rad / m) falls below; [0, 1]
  int fixed = 0;             // node whose pose is held; [0, nodes)
  // Per-edge factor on the information (empty = 1 for every edge; else one per edge, >= 0):
  // lets the caller switch off edges it found to be outliers without copying the graph.
  std::vector<double> edge_scale;
  void validate() const;
};

struct RelaxResult {
  int iterations = 0;
  double initial_error = 0.0;  // Σ eᵀΩe before
  double final_error = 0.0;    // and after
  bool converged = false;      // the update fell below epsilon (or the graph was already consistent)
  std::vector<Transform> poses;  // T_map_scan per node
};

// Does not modify the graph; the caller writes the poses back with set_pose().
// Nodes that no edge reaches from `fixed` keep their pose. Throws
// InvalidArgument for out-of-range parameters.
RelaxResult relax_pose_graph(const ScanGraph& graph, const RelaxParams& params);

// Σ eᵀΩe of the graph at the given poses (one per node).
double pose_graph_error(const ScanGraph& graph, std::span<const Transform> poses,
                        std::span<const double> edge_scale = {});

// The residual e (rotation vector, translation) of one edge at the given poses.
Eigen::Matrix<double, 6, 1> edge_residual(const ScanEdge& edge, const Transform& T_map_from,
                                          const Transform& T_map_to);

// ∂e/∂δ of that residual for right perturbations δ = (ω, v) of the "from" and the "to"
// pose (analytic; central differences within 0.14 rad of a half turn, where Log_SO3 is
// singular). Returns the residual itself, computed on the way (= edge_residual()).
Eigen::Matrix<double, 6, 1> edge_jacobians(const ScanEdge& edge, const Transform& T_map_from,
                                           const Transform& T_map_to, Eigen::Matrix<double, 6, 6>& J_from,
                                           Eigen::Matrix<double, 6, 6>& J_to);

// Information of a point-to-point ICP result (LUM-style, see above): `points` are the
// source scan's points in its own frame that found a partner, `rmse` the ICP RMSE
// (floored at `min_sigma` m), `scale` multiplies the sum (e.g. inliers / points.size()
// when `points` is the whole scan rather than the matched part).
Eigen::Matrix<double, 6, 6> icp_information(std::span<const Point3f> points, double rmse, double scale = 1.0,
                                            double min_sigma = 1e-3);

}  // namespace rescuemap
