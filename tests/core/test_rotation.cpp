#include <cmath>
#include <numbers>
#include <random>

#include <gtest/gtest.h>

#include "rescuemap/core/frame_3dtk.hpp"
#include "rescuemap/core/rotation.hpp"
#include "rescuemap/core/transform.hpp"

namespace rescuemap {
namespace {

Eigen::Matrix3d random_rotation(std::mt19937& rng) {
  std::normal_distribution<double> n(0.0, 1.0);
  Eigen::Quaterniond q(n(rng), n(rng), n(rng), n(rng));
  return q.normalized().toRotationMatrix();
}

TEST(Rotation, EulerXyzMatches3dtkFormula) {
  // 3DTK globals.icc EulerToMatrix4, written out element by element (column-major there).
  const double a = 0.3, b = -0.7, c = 1.9;
  const double sx = std::sin(a), cx = std::cos(a), sy = std::sin(b), cy = std::cos(b), sz = std::sin(c),
               cz = std::cos(c);
  Eigen::Matrix3d expected;
  expected << cy * cz, -cy * sz, sy,                                  //
      sx * sy * cz + cx * sz, -sx * sy * sz + cx * cz, -sx * cy,      //
      -cx * sy * cz + sx * sz, cx * sy * sz + sx * cz, cx * cy;
  EXPECT_LT((rotation_from_euler_xyz({a, b, c}) - expected).cwiseAbs().maxCoeff(), 1e-15);
}

TEST(Rotation, RoundTripsOverRandomRotations) {
  std::mt19937 rng(42);
  for (int i = 0; i < 1000; ++i) {
    const Eigen::Matrix3d R = random_rotation(rng);
    EXPECT_LT((rotation_from_euler_xyz(euler_xyz_from_rotation(R)) - R).norm(), 1e-12);
    const Eigen::Vector3d rpy = rpy_from_rotation(R);
    EXPECT_LT((rotation_from_rpy(rpy[0], rpy[1], rpy[2]) - R).norm(), 1e-12);
    EXPECT_LT((rotation_from_quaternion(quaternion_from_rotation(R)) - R).norm(), 1e-12);
    EXPECT_GE(quaternion_from_rotation(R).w(), 0.0);
    EXPECT_LT((rotation_from_rotation_vector(rotation_vector_from_rotation(R)) - R).norm(), 1e-12);
  }
}

TEST(Rotation, GimbalLockStillRoundTrips) {
  for (double b : {std::numbers::pi / 2, -std::numbers::pi / 2}) {
    const Eigen::Matrix3d R = rotation_from_euler_xyz({0.4, b, -0.2});
    EXPECT_LT((rotation_from_euler_xyz(euler_xyz_from_rotation(R)) - R).norm(), 1e-9);
  }
}

TEST(Rotation, RotationAngleIsAccurateNearZeroAndPi) {
  EXPECT_NEAR(rotation_angle(make_transform(rotation_from_rpy(1e-9, 0, 0), {0, 0, 0})), 1e-9, 1e-15);
  EXPECT_NEAR(rotation_angle(make_transform(rotation_from_rpy(0, 0, std::numbers::pi - 1e-7), {0, 0, 0})),
              std::numbers::pi - 1e-7, 1e-12);
}

TEST(Frame3dtk, ReflectionHasNegativeDeterminantAndPosesStayProper) {
  EXPECT_NEAR(frame3dtk::S().determinant(), -1.0, 1e-15);
  std::mt19937 rng(7);
  for (int i = 0; i < 100; ++i) {
    Eigen::Matrix4d M = Eigen::Matrix4d::Identity();
    M.topLeftCorner<3, 3>() = random_rotation(rng);
    M.topRightCorner<3, 1>() = Eigen::Vector3d::Random() * 500.0;
    const Transform T = frame3dtk::pose_to_ours(M);
    EXPECT_NEAR(T.linear().determinant(), 1.0, 1e-12);
    EXPECT_LT((frame3dtk::pose_to_3dtk(T) - M).cwiseAbs().maxCoeff(), 1e-9);
    // A point mapped through the pose agrees in both frames.
    const Eigen::Vector3d p3 = Eigen::Vector3d::Random() * 300.0;
    const Eigen::Vector3d world3 = M.topLeftCorner<3, 3>() * p3 + M.topRightCorner<3, 1>();
    EXPECT_LT((T * frame3dtk::point_to_ours(p3) - frame3dtk::point_to_ours(world3)).norm(), 1e-12);
  }
}

TEST(Frame3dtk, AxesMapAsDocumented) {
  // 3DTK: x right, y up, z forward, cm. Ours: x forward, y left, z up, m.
  EXPECT_TRUE(frame3dtk::point_to_ours({0, 0, 100}).isApprox(Eigen::Vector3d(1, 0, 0)));   // forward
  EXPECT_TRUE(frame3dtk::point_to_ours({-100, 0, 0}).isApprox(Eigen::Vector3d(0, 1, 0)));  // left
  EXPECT_TRUE(frame3dtk::point_to_ours({0, 100, 0}).isApprox(Eigen::Vector3d(0, 0, 1)));   // up
}

TEST(Transform, RigidFromMatrixRejectsReflectionsAndScales) {
  Eigen::Matrix4d M = Eigen::Matrix4d::Identity();
  M(0, 0) = -1;
  EXPECT_THROW(rigid_from_matrix(M), std::invalid_argument);
  M = Eigen::Matrix4d::Identity() * 2.0;
  EXPECT_THROW(rigid_from_matrix(M), std::invalid_argument);
  M = Eigen::Matrix4d::Identity();
  M(0, 1) = 1e-5;  // slightly off, as text with few decimals: projected back
  EXPECT_TRUE(is_rigid(rigid_from_matrix(M).matrix(), 1e-12));
}

}  // namespace
}  // namespace rescuemap
