#include <cmath>

#include <gtest/gtest.h>

#include "rescuemap/core/error.hpp"
#include "rescuemap/core/rotation.hpp"
#include "rescuemap/mapping/rejection.hpp"

namespace rescuemap {
namespace {

TEST(Rejection, OdometryJumpBounds) {
  RejectionParams p;
  p.max_jump_translation = 1.0;
  p.max_jump_rotation_deg = 30.0;
  const Transform a = make_transform(rotation_from_rpy(0, 0, 1.0), Eigen::Vector3d(10, 5, 0));
  Transform b = a * make_transform(Eigen::Matrix3d::Identity(), Eigen::Vector3d(0.9, 0, 0));
  EXPECT_FALSE(check_odometry_jump(a, b, p).has_value());
  b = a * make_transform(Eigen::Matrix3d::Identity(), Eigen::Vector3d(0, 1.1, 0));
  auto r = check_odometry_jump(a, b, p);
  ASSERT_TRUE(r.has_value());
  EXPECT_NE(r->find("odometry jump 1.1 m"), std::string::npos) << *r;
  b = a * make_transform(rotation_from_rpy(0, 0, 31.0 * M_PI / 180.0), Eigen::Vector3d::Zero());
  r = check_odometry_jump(a, b, p);
  ASSERT_TRUE(r.has_value());
  EXPECT_NE(r->find("deg"), std::string::npos) << *r;
  b = a * make_transform(rotation_from_rpy(0, 0, 29.0 * M_PI / 180.0), Eigen::Vector3d::Zero());
  EXPECT_FALSE(check_odometry_jump(a, b, p).has_value());
}

TEST(Rejection, InlierRatio) {
  RejectionParams p;
  EXPECT_DOUBLE_EQ(p.min_inlier_ratio, 0.30);
  EXPECT_TRUE(check_inlier_ratio(0.29, p).has_value());
  EXPECT_FALSE(check_inlier_ratio(0.30, p).has_value());
  EXPECT_EQ(*check_inlier_ratio(0.25, p), "correspondence share 0.25 < 0.3");
  // A share just under the bound says so, not "0.3 < 0.3".
  EXPECT_EQ(*check_inlier_ratio(0.2999834, p), "correspondence share 0.29998 < 0.3");
  p.min_inlier_ratio = 1.5;
  EXPECT_THROW(p.validate(), InvalidArgument);
  p.min_inlier_ratio = 0.3;
  p.max_jump_rotation_deg = 200;
  try {
    p.validate();
    FAIL();
  } catch (const InvalidArgument& e) {
    EXPECT_NE(std::string(e.what()).find("rejection.max_jump_rotation_deg"), std::string::npos);
    EXPECT_NE(std::string(e.what()).find("[0.001, 180]"), std::string::npos);
  }
}

}  // namespace
}  // namespace rescuemap
