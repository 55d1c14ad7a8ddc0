#pragma once
// The Gauss-Newton step on SE(3) shared by the linearised minimisers
// (point-to-plane, GICP): solves JᵀWJ x = −JᵀWr for x = (ω, t), the rotation
// taken about a reference point c and mapped back to an exact rotation
// exp([ω]×), so every step is a rigid transform.

#include <cstddef>
#include <string>

#include <Eigen/Core>

#include "rescuemap/icp/minimizers/minimizer.hpp"

namespace rescuemap {

using Matrix6d = Eigen::Matrix<double, 6, 6>;
using Vector6d = Eigen::Matrix<double, 6, 1>;

namespace detail {

// T_m_d = [R | c + t − R c]. `count` pairs must be >= `min_count`; `what`
// names the minimiser in failure messages. The degeneracy test is on the
// eigenvalues of JᵀJ with the rotation block scaled by the lever arm
// L² = tr(JᵀJ_ωω) / tr(JᵀJ_tt), so both blocks are in metres and the test
// does not depend on the unit.
MinimizerResult solve_linearised_step(std::size_t count, std::size_t min_count, double sum_w, const Matrix6d& JtJ,
                                      const Vector6d& Jtr, const Eigen::Vector3d& ref, const std::string& what);

}  // namespace detail
}  // namespace rescuemap
