#include "rescuemap/mapping/pose_uncertainty.hpp"

#include <cmath>

#include "rescuemap/core/error.hpp"
#include "rescuemap/core/rotation.hpp"
#include "rescuemap/core/units.hpp"
#include "rescuemap/mapping/mapper_schema.hpp"

namespace rescuemap {

void DriftModel::validate() const { config::check(drift_schema(), *this, "loop."); }

Matrix6d step_covariance(const Transform& Z, const DriftModel& m) {
  const double d = Z.translation().norm();
  const double st = m.drift_translation * d + m.floor_translation;
  const double sr = (m.drift_rotation_deg * d + m.floor_rotation_deg) * kDeg;
  Eigen::Matrix<double, 6, 1> var;
  var << sr * sr, sr * sr, sr * sr, st * st, st * st, st * st;
  return var.asDiagonal();
}

Matrix6d compound_covariance(const Matrix6d& sigma_i, const Transform& Z, const Matrix6d& sigma_z) {
  const Eigen::Matrix3d Rt = Z.linear().transpose();
  Matrix6d J = Matrix6d::Zero();
  J.topLeftCorner<3, 3>() = Rt;
  J.bottomLeftCorner<3, 3>() = -Rt * skew(Z.translation());
  J.bottomRightCorner<3, 3>() = Rt;
  Matrix6d s = J * sigma_i * J.transpose() + sigma_z;
  return 0.5 * (s + s.transpose());
}

Eigen::Matrix3d position_covariance_in_map(const Transform& T_map_scan, const Matrix6d& sigma) {
  const Eigen::Matrix3d R = T_map_scan.linear();
  return R * sigma.bottomRightCorner<3, 3>() * R.transpose();
}

}  // namespace rescuemap
