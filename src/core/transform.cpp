#include "rescuemap/core/transform.hpp"

#include <cmath>

#include <Eigen/SVD>

#include "rescuemap/core/error.hpp"

namespace rescuemap {

Transform make_transform(const Eigen::Matrix3d& R, const Eigen::Vector3d& t) {
  Transform T = Transform::Identity();
  T.linear() = R;
  T.translation() = t;
  return T;
}

bool is_rigid(const Eigen::Matrix4d& M, double tol) {
  if (!M.allFinite()) return false;
  const Eigen::Matrix3d R = M.topLeftCorner<3, 3>();
  if ((R.transpose() * R - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff() > tol) return false;
  if (std::abs(R.determinant() - 1.0) > tol) return false;
  return (M.row(3) - Eigen::RowVector4d(0, 0, 0, 1)).cwiseAbs().maxCoeff() <= tol;
}

Transform rigid_from_matrix(const Eigen::Matrix4d& M, double tol) {
  if (!is_rigid(M, tol))
    throw InvalidArgument("matrix is not a rigid transform (orthonormal rotation with det +1 and last row 0 0 0 1, "
                          "tolerance " + std::to_string(tol) + ")");
  // Nearest rotation in the Frobenius norm: R = U·Vᵀ of the SVD (polar decomposition).
  Eigen::JacobiSVD<Eigen::Matrix3d> svd(M.topLeftCorner<3, 3>(), Eigen::ComputeFullU | Eigen::ComputeFullV);
  Eigen::Matrix3d R = svd.matrixU() * svd.matrixV().transpose();
  return make_transform(R, M.topRightCorner<3, 1>());
}

double rotation_angle(const Transform& T) {
  // atan2 form is accurate for small and large angles alike (acos is not near 0).
  const Eigen::Matrix3d R = T.linear();
  const Eigen::Vector3d w(R(2, 1) - R(1, 2), R(0, 2) - R(2, 0), R(1, 0) - R(0, 1));
  return std::atan2(0.5 * w.norm(), 0.5 * (R.trace() - 1.0));
}

double translation_norm(const Transform& T) { return T.translation().norm(); }

void transform_in_place(const Transform& T, std::span<Point3f> points) {
  const Eigen::Matrix3d R = T.linear();
  const Eigen::Vector3d t = T.translation();
  for (auto& p : points) p = (R * p.cast<double>() + t).cast<float>();
}

PointCloud transformed(const PointCloud& cloud, const Transform& T) {
  PointCloud out = cloud;
  transform_in_place(T, out.points);
  if (out.has_normals()) {
    const Eigen::Matrix3f R = T.linear().cast<float>();
    for (auto& n : out.normals) n = R * n;
  }
  return out;
}

}  // namespace rescuemap
