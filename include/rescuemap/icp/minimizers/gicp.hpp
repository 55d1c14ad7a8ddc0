#pragma once
// Generalized-ICP minimiser (Segal, Haehnel & Thrun, "Generalized-ICP", RSS
// 2009, eq. 2): minimises Σ w_i e_iᵀ Ω_i e_i with e_i = R·d_i + t − m_i and
// Ω_i = (C_m,i + R C_d,i Rᵀ)⁻¹, the combined covariance of the pair taken at
// the current rotation. One Gauss-Newton step per ICP iteration: with the data
// points already moved by the current estimate, the perturbation
// d' = d + ω × (d − c) + t gives J_i = [−[d_i − c]× , I] (3x6) and the normal
// equations Σ w JᵀΩJ x = −Σ w JᵀΩe (the fused covariance is held fixed within
// the step, as in small_gicp and Open3D). Point-to-point is the special case
// Ω = I; point-to-plane the limit of C = n nᵀ.

#include <cstddef>
#include <span>

#include <Eigen/Core>

#include "rescuemap/icp/minimizers/linearised_step.hpp"
#include "rescuemap/icp/minimizers/minimizer.hpp"

namespace rescuemap {

// Additive like PairStatistics: blocks with the same reference merge in a fixed order.
struct GicpStatistics {
  Eigen::Vector3d ref = Eigen::Vector3d::Zero();  // c: the centre of rotation
  std::size_t count = 0;
  double sum_w = 0.0;
  double cost = 0.0;                 // Σ w eᵀΩe before the step (the Mahalanobis objective)
  Matrix6d JtJ = Matrix6d::Zero();   // Σ w JᵀΩJ
  Vector6d Jtr = Vector6d::Zero();   // Σ w JᵀΩe

  GicpStatistics() = default;
  explicit GicpStatistics(const Eigen::Vector3d& reference) : ref(reference) {}

  // d: data point moved by the current estimate; info: Ω = (C_m + R C_d Rᵀ)⁻¹.
  void add(const Eigen::Vector3d& m, const Eigen::Vector3d& d, const Eigen::Matrix3d& info, double w = 1.0) {
    const Eigen::Vector3d p = d - ref;
    const Eigen::Vector3d e = d - m;
    // A = −[p]×, so A x = −p × x = x × p.
    Eigen::Matrix3d A;
    A << 0.0, p.z(), -p.y(), -p.z(), 0.0, p.x(), p.y(), -p.x(), 0.0;
    const Eigen::Matrix3d AtO = A.transpose() * info;
    const Eigen::Vector3d Oe = info * e;
    ++count;
    sum_w += w;
    cost += w * e.dot(Oe);
    JtJ.topLeftCorner<3, 3>().noalias() += w * (AtO * A);
    JtJ.topRightCorner<3, 3>().noalias() += w * AtO;
    JtJ.bottomLeftCorner<3, 3>().noalias() += w * AtO.transpose();
    JtJ.bottomRightCorner<3, 3>().noalias() += w * info;
    Jtr.head<3>().noalias() += w * (A.transpose() * Oe);
    Jtr.tail<3>().noalias() += w * Oe;
  }
  void merge(const GicpStatistics& other);  // throws InvalidArgument for a different reference
};

// Ω = (C_m + R C_d Rᵀ)⁻¹ for one pair (C symmetric positive definite after
// the Segal regularisation; a singular sum gives the identity).
Eigen::Matrix3d gicp_information(const Eigen::Matrix3d& C_m, const Eigen::Matrix3d& C_d, const Eigen::Matrix3d& R);

// T_m_d from the normal equations (one Gauss-Newton step); kDegenerate when
// they are singular.
MinimizerResult minimize_gicp(const GicpStatistics& s);

// Direct entry point from explicit pairs and covariances (tests, tools):
// one step from the identity, reference = mean of d, Ω from C_m + C_d.
MinimizerResult minimize_gicp_pairs(std::span<const Eigen::Vector3d> m, std::span<const Eigen::Vector3d> d,
                                    std::span<const Eigen::Matrix3d> C_m, std::span<const Eigen::Matrix3d> C_d,
                                    std::span<const double> weights = {});

}  // namespace rescuemap
