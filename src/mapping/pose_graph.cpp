#include "rescuemap/mapping/pose_graph.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <queue>

#include <Eigen/SparseCholesky>
#include <Eigen/SparseCore>

#include "rescuemap/core/error.hpp"
#include "rescuemap/core/rotation.hpp"

namespace rescuemap {

namespace {
using Vector6d = Eigen::Matrix<double, 6, 1>;
using Matrix6d = Eigen::Matrix<double, 6, 6>;

// T · Exp(δ) in the SO(3)×R³ right perturbation used throughout: (R·Exp(ω), t + R·v).
Transform perturbed(const Transform& T, const Vector6d& d) {
  const Eigen::Matrix3d R = T.linear();
  return make_transform(R * rotation_from_rotation_vector(d.head<3>()), T.translation() + R * d.tail<3>());
}

// Nodes connected to `fixed` by some chain of edges (the others have no
// measurement tying them to the gauge, so they are left alone).
std::vector<bool> reachable(const ScanGraph& graph, int fixed) {
  std::vector<bool> seen(graph.num_nodes(), false);
  std::queue<int> q;
  seen[static_cast<std::size_t>(fixed)] = true;
  q.push(fixed);
  while (!q.empty()) {
    const int u = q.front();
    q.pop();
    for (std::size_t e : graph.node(u).edges) {
      const ScanEdge& edge = graph.edges()[e];
      const int v = edge.from == u ? edge.to : edge.from;
      if (!seen[static_cast<std::size_t>(v)]) {
        seen[static_cast<std::size_t>(v)] = true;
        q.push(v);
      }
    }
  }
  return seen;
}
}  // namespace

void RelaxParams::validate() const {
  require_in_range("relax.max_iterations", max_iterations, 1, 10000);
  require_in_range("relax.epsilon", epsilon, 0.0, 1.0);
  if (fixed < 0) throw InvalidArgument("relax.fixed = " + std::to_string(fixed) + " must be a node index >= 0");
  for (double s : edge_scale)
    if (!(s >= 0.0) || !std::isfinite(s)) throw InvalidArgument("relax.edge_scale: factors must be finite and >= 0");
}

Vector6d edge_residual(const ScanEdge& edge, const Transform& T_map_from, const Transform& T_map_to) {
  const Transform E = edge.T_to_from * T_map_from.inverse() * T_map_to;  // Z⁻¹ · T_from⁻¹ · T_to
  Vector6d e;
  e.head<3>() = rotation_vector_from_rotation(E.linear());
  e.tail<3>() = E.translation();
  return e;
}

namespace {
// Central differences of the exact residual: the fallback near a half turn, where
// Log_SO3 and its Jacobian are singular.
void numeric_jacobians(const ScanEdge& edge, const Transform& Ti, const Transform& Tj, Matrix6d& Ji, Matrix6d& Jj) {
  constexpr double kStep = 1e-6;
  for (int c = 0; c < 6; ++c) {
    Vector6d d = Vector6d::Zero();
    d[c] = kStep;
    Ji.col(c) =
        (edge_residual(edge, perturbed(Ti, d), Tj) - edge_residual(edge, perturbed(Ti, -d), Tj)) / (2.0 * kStep);
    Jj.col(c) =
        (edge_residual(edge, Ti, perturbed(Tj, d)) - edge_residual(edge, Ti, perturbed(Tj, -d))) / (2.0 * kStep);
  }
}
}  // namespace

Vector6d edge_jacobians(const ScanEdge& edge, const Transform& T_map_from, const Transform& T_map_to,
                        Eigen::Matrix<double, 6, 6>& J_from, Eigen::Matrix<double, 6, 6>& J_to) {
  // With A = Z⁻¹ (rotation R_A), E = A · T_from⁻¹ · T_to, φ = Log(R_E), d = R_from⁻¹ (t_to − t_from):
  //   to:   R_E Exp(ω)                       ⇒ ∂φ/∂ω = J_r⁻¹(φ);  ∂t_E/∂v = R_E
  //   from: R_A Exp(−ω) R_from⁻¹ R_to = R_E Exp(−R_Eᵀ R_A ω)  ⇒ ∂φ/∂ω = −J_r⁻¹(φ) R_Eᵀ R_A
  //         R_A Exp(−ω)(d − v)               ⇒ ∂t_E/∂ω = R_A [d]×;  ∂t_E/∂v = −R_A
  // with the inverse of SO(3)'s right Jacobian (Barfoot, "State Estimation for Robotics",
  // 2017, the SO(3) Jacobians; Solà et al. 2018, "A micro Lie theory"):
  //   J_r⁻¹(φ) = I + ½[φ]× + (1/θ² − (1 + cos θ)/(2θ sin θ)) [φ]×².
  // It replaces 24 residual evaluations per edge (central differences), most of a
  // closure's optimisation time on a few hundred scans.
  const Transform E = edge.T_to_from * T_map_from.inverse() * T_map_to;
  const Eigen::Vector3d phi = rotation_vector_from_rotation(E.linear());
  Vector6d e;  // as edge_residual()
  e.head<3>() = phi;
  e.tail<3>() = E.translation();
  const double theta = phi.norm();
  if (theta > 3.0) {  // within 0.14 rad of a half turn
    numeric_jacobians(edge, T_map_from, T_map_to, J_from, J_to);
    return e;
  }
  const Eigen::Matrix3d P = skew(phi);
  // The coefficient's series below 1e-4 rad: 1/12 + θ²/720.
  const double c = theta < 1e-4 ? 1.0 / 12.0 + theta * theta / 720.0
                                : 1.0 / (theta * theta) - (1.0 + std::cos(theta)) / (2.0 * theta * std::sin(theta));
  const Eigen::Matrix3d Jr_inv = Eigen::Matrix3d::Identity() + 0.5 * P + c * P * P;
  const Eigen::Matrix3d RA = edge.T_to_from.linear();
  const Eigen::Matrix3d RE = E.linear();
  const Eigen::Vector3d d = T_map_from.linear().transpose() * (T_map_to.translation() - T_map_from.translation());
  J_to.setZero();
  J_to.topLeftCorner<3, 3>() = Jr_inv;
  J_to.bottomRightCorner<3, 3>() = RE;
  J_from.setZero();
  J_from.topLeftCorner<3, 3>() = -Jr_inv * RE.transpose() * RA;
  J_from.bottomLeftCorner<3, 3>() = RA * skew(d);
  J_from.bottomRightCorner<3, 3>() = -RA;
  return e;
}

double pose_graph_error(const ScanGraph& graph, std::span<const Transform> poses, std::span<const double> edge_scale) {
  if (poses.size() != graph.num_nodes())
    throw InvalidArgument("pose_graph_error: " + std::to_string(poses.size()) + " poses for " +
                          std::to_string(graph.num_nodes()) + " nodes");
  if (!edge_scale.empty() && edge_scale.size() != graph.num_edges())
    throw InvalidArgument("pose_graph_error: edge_scale needs one factor per edge");
  double sum = 0.0;
  for (std::size_t k = 0; k < graph.num_edges(); ++k) {
    const ScanEdge& edge = graph.edges()[k];
    const Vector6d e = edge_residual(edge, poses[static_cast<std::size_t>(edge.from)],
                                     poses[static_cast<std::size_t>(edge.to)]);
    sum += (edge_scale.empty() ? 1.0 : edge_scale[k]) * e.dot(edge.information_matrix * e);
  }
  return sum;
}

Matrix6d icp_information(std::span<const Point3f> points, double rmse, double scale, double min_sigma) {
  require_in_range("icp_information.scale", scale, 0.0, 1e12);
  require_in_range("icp_information.min_sigma", min_sigma, 1e-12, 1e6);
  // Σ J_kᵀ J_k with J_k = [−[p]×, I]: [[Σ[p]×ᵀ[p]×, Σ[p]×ᵀ], [Σ[p]×, n·I]] (Borrmann et al. 2008, eq. for the
  // point-pair covariance, with isotropic pair noise σ²).
  Eigen::Matrix3d sxx = Eigen::Matrix3d::Zero();
  Eigen::Vector3d sp = Eigen::Vector3d::Zero();
  double n = 0.0;
  for (const Point3f& pf : points) {
    if (!pf.allFinite()) continue;
    const Eigen::Vector3d p = pf.cast<double>();
    sxx += p.squaredNorm() * Eigen::Matrix3d::Identity() - p * p.transpose();  // [p]×ᵀ[p]×
    sp += p;
    n += 1.0;
  }
  const Eigen::Matrix3d cross = skew(sp);  // Σ[p]×
  Matrix6d H;
  H.topLeftCorner<3, 3>() = sxx;
  // J = [−[p]×, I] ⇒ JᵀJ = [[[p]×ᵀ[p]×, −[p]×ᵀ], [−[p]×, I]]; −[p]×ᵀ = [p]×, so the blocks are
  // (top right) Σ[p]× and (bottom left) −Σ[p]× = Σ[p]×ᵀ.
  H.bottomRightCorner<3, 3>() = n * Eigen::Matrix3d::Identity();
  H.topRightCorner<3, 3>() = cross;
  H.bottomLeftCorner<3, 3>() = cross.transpose();
  const double sigma = std::max(rmse, min_sigma);
  H *= scale / (sigma * sigma);
  // A ridge of 1e-9 of the trace keeps a degenerate set (all points on a line) positive definite.
  H += (1e-9 * std::max(H.trace(), 1e-12)) * Matrix6d::Identity();
  return 0.5 * (H + H.transpose());
}

RelaxResult relax_pose_graph(const ScanGraph& graph, const RelaxParams& params) {
  params.validate();
  const std::size_t n = graph.num_nodes();
  RelaxResult result;
  for (std::size_t i = 0; i < n; ++i) result.poses.push_back(graph.node(static_cast<int>(i)).T_map_scan);
  if (n == 0) {
    result.converged = true;
    return result;
  }
  if (static_cast<std::size_t>(params.fixed) >= n)
    throw InvalidArgument("relax.fixed = " + std::to_string(params.fixed) + " is not a node of the graph [0, " +
                          std::to_string(n - 1) + "]");
  // Variable numbering: every reachable node except the fixed one.
  const std::vector<bool> live = reachable(graph, params.fixed);
  std::vector<int> var(n, -1);
  int nv = 0;
  for (std::size_t i = 0; i < n; ++i)
    if (live[i] && static_cast<int>(i) != params.fixed) var[i] = nv++;
  if (!params.edge_scale.empty() && params.edge_scale.size() != graph.num_edges())
    throw InvalidArgument("relax.edge_scale has " + std::to_string(params.edge_scale.size()) + " factors for " +
                          std::to_string(graph.num_edges()) + " edges");
  const std::span<const double> scale(params.edge_scale);
  result.initial_error = pose_graph_error(graph, result.poses, scale);
  result.final_error = result.initial_error;
  if (nv == 0 || graph.num_edges() == 0) {
    result.converged = true;
    return result;
  }
  const auto dim = static_cast<Eigen::Index>(6 * nv);
  std::vector<Transform>& poses = result.poses;
  double error = result.initial_error;
  double lambda = 1e-6;  // LM damping, relative to the diagonal
  Eigen::SimplicialLDLT<Eigen::SparseMatrix<double>> solver;
  bool pattern_done = false;
  for (int it = 0; it < params.max_iterations; ++it) {
    result.iterations = it + 1;
    // Build H δ = −b (Gauss-Newton normal equations, Grisetti et al. 2010 eq. 22-25).
    std::vector<Eigen::Triplet<double>> trip;
    trip.reserve(graph.num_edges() * 4 * 36);
    Eigen::VectorXd b = Eigen::VectorXd::Zero(dim);
    for (std::size_t k = 0; k < graph.num_edges(); ++k) {
      const ScanEdge& edge = graph.edges()[k];
      if (!scale.empty() && scale[k] == 0.0) continue;
      const int vi = var[static_cast<std::size_t>(edge.from)], vj = var[static_cast<std::size_t>(edge.to)];
      if (vi < 0 && vj < 0) continue;
      const Transform& Ti = poses[static_cast<std::size_t>(edge.from)];
      const Transform& Tj = poses[static_cast<std::size_t>(edge.to)];
      Matrix6d Ji, Jj;  // ∂e/∂δ_from, ∂e/∂δ_to
      const Vector6d e = edge_jacobians(edge, Ti, Tj, Ji, Jj);
      const Matrix6d W = (scale.empty() ? 1.0 : scale[k]) * edge.information_matrix;
      auto add_block = [&](int r, int c, const Matrix6d& B) {
        for (int a = 0; a < 6; ++a)
          for (int q = 0; q < 6; ++q) trip.emplace_back(6 * r + a, 6 * c + q, B(a, q));
      };
      if (vi >= 0) {
        add_block(vi, vi, Ji.transpose() * W * Ji);
        b.segment<6>(6 * vi) += Ji.transpose() * W * e;
      }
      if (vj >= 0) {
        add_block(vj, vj, Jj.transpose() * W * Jj);
        b.segment<6>(6 * vj) += Jj.transpose() * W * e;
      }
      if (vi >= 0 && vj >= 0) {
        add_block(vi, vj, Ji.transpose() * W * Jj);
        add_block(vj, vi, Jj.transpose() * W * Ji);
      }
    }
    Eigen::SparseMatrix<double> H(dim, dim);
    H.setFromTriplets(trip.begin(), trip.end());
    const Eigen::VectorXd diag = H.diagonal();
    // Levenberg-Marquardt: retry with more damping until the error drops.
    bool improved = false;
    double step_norm = 0.0;
    for (int attempt = 0; attempt < 12 && !improved; ++attempt) {
      Eigen::SparseMatrix<double> A = H;
      for (Eigen::Index k = 0; k < dim; ++k) A.coeffRef(k, k) += lambda * std::max(diag[k], 1e-12);
      if (!pattern_done) {
        solver.analyzePattern(A);
        pattern_done = true;
      }
      solver.factorize(A);
      if (solver.info() != Eigen::Success) {
        lambda *= 10.0;
        continue;
      }
      const Eigen::VectorXd delta = solver.solve(-b);
      if (!delta.allFinite()) {
        lambda *= 10.0;
        continue;
      }
      std::vector<Transform> trial = poses;
      for (std::size_t i = 0; i < n; ++i)
        if (var[i] >= 0) trial[i] = perturbed(poses[i], delta.segment<6>(6 * var[i]));
      const double trial_error = pose_graph_error(graph, trial, scale);
      step_norm = delta.lpNorm<Eigen::Infinity>();
      if (trial_error <= error) {
        improved = true;
        poses = std::move(trial);
        error = trial_error;
        lambda = std::max(lambda / 10.0, 1e-12);
      } else {
        lambda *= 10.0;
      }
    }
    if (!improved || step_norm < params.epsilon) {
      // No damping lowers the error any more: at a minimum (to numerical precision).
      result.converged = true;
      break;
    }
  }
  result.final_error = error;
  return result;
}

}  // namespace rescuemap
