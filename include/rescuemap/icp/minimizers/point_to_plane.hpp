#pragma once
// Linearised point-to-plane minimiser (Chen & Medioni 1992; the small-angle
// linearisation of Low 2004): minimises Σ w_i ((R·d_i + t − m_i)·n_i)² with
// R ≈ I + [ω]×, i.e. the 6x6 normal equations JᵀJ x = −Jᵀr with
// J_i = [(d_i − c) × n_i ; n_i], r_i = (d_i − m_i)·n_i, x = (ω, t), the rotation
// taken about a reference point c. The solution is mapped back to an exact
// rotation R = exp([ω]×), so each ICP iteration yields a rigid transform.

#include <cstddef>
#include <span>

#include <Eigen/Core>

#include "rescuemap/icp/minimizers/linearised_step.hpp"
#include "rescuemap/icp/minimizers/minimizer.hpp"

namespace rescuemap {

// Additive like PairStatistics: blocks with the same reference merge in a fixed order.
struct PlaneStatistics {
  Eigen::Vector3d ref = Eigen::Vector3d::Zero();  // c: subtracted from m and d, the centre of rotation
  std::size_t count = 0;
  double sum_w = 0.0;
  Matrix6d JtJ = Matrix6d::Zero();  // Σ w J Jᵀ
  Vector6d Jtr = Vector6d::Zero();  // Σ w J r

  PlaneStatistics() = default;
  explicit PlaneStatistics(const Eigen::Vector3d& reference) : ref(reference) {}

  // n must be a unit normal at m.
  void add(const Eigen::Vector3d& m, const Eigen::Vector3d& d, const Eigen::Vector3d& n, double w = 1.0) {
    const Eigen::Vector3d dd = d - ref;
    Vector6d J;
    J.head<3>() = dd.cross(n);
    J.tail<3>() = n;
    const double res = (d - m).dot(n);
    ++count;
    sum_w += w;
    JtJ.noalias() += (w * J) * J.transpose();
    Jtr += (w * res) * J;
  }
  void merge(const PlaneStatistics& other);  // throws InvalidArgument for a different reference
};

// T_m_d from the normal equations; kDegenerate when JᵀJ is singular (e.g. all
// normals parallel: a single plane leaves in-plane motion free). The test is
// on the eigenvalues of JᵀJ with the rotation block scaled by the pairs'
// extent, so it does not depend on units.
MinimizerResult minimize_point_to_plane(const PlaneStatistics& s);

// Direct entry point from explicit pairs; reference = mean of d.
MinimizerResult minimize_point_to_plane_pairs(std::span<const Eigen::Vector3d> m, std::span<const Eigen::Vector3d> d,
                                              std::span<const Eigen::Vector3d> normals,
                                              std::span<const double> weights = {});

}  // namespace rescuemap
