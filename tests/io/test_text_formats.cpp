// uos/XYZ text, .pose, .frames, TUM: small hand-written files with known answers.

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "io_test_util.hpp"
#include "rescuemap/core/frame_3dtk.hpp"
#include "rescuemap/core/rotation.hpp"
#include "rescuemap/io/cloud_io.hpp"
#include "rescuemap/io/pose_io.hpp"
#include "rescuemap/io/trajectory_io.hpp"

using namespace rescuemap;
using rescuemap::testing::pose_diff;
using rescuemap::testing::expect_parse_error;
using rescuemap::testing::TempDir;
using rescuemap::testing::write_text;
using W = ParseError::Where;

TEST(FormatFromPath, ByExtension) {
  EXPECT_EQ(cloud_format_from_path("a/scan000.3d"), CloudFormat::kUos);
  EXPECT_EQ(cloud_format_from_path("scan000.ASC"), CloudFormat::kUos);
  EXPECT_EQ(cloud_format_from_path("x.ply"), CloudFormat::kPly);
  EXPECT_EQ(cloud_format_from_path("x.pcd"), CloudFormat::kPcd);
  EXPECT_EQ(cloud_format_from_path("x.xyz"), CloudFormat::kXyz);
  EXPECT_EQ(cloud_format_from_path("x.txt"), CloudFormat::kXyz);
  EXPECT_EQ(cloud_format_from_path("000000.bin"), CloudFormat::kKittiBin);
  EXPECT_THROW(cloud_format_from_path("x.las"), InvalidArgument);
}

TEST(Uos, HeaderLineIsSkippedAndFrameConverted) {
  TempDir d;
  const auto p = write_text(d / "scan000.3d", "360 x 225\n100 200 300\n-50 0 25\n");
  const PointCloud c = read_cloud(p);
  ASSERT_EQ(c.size(), 2u);
  // x = z3/100, y = -x3/100, z = y3/100
  EXPECT_FLOAT_EQ(c.points[0].x(), 3.0f);
  EXPECT_FLOAT_EQ(c.points[0].y(), -1.0f);
  EXPECT_FLOAT_EQ(c.points[0].z(), 2.0f);
  EXPECT_FLOAT_EQ(c.points[1].x(), 0.25f);
  EXPECT_FLOAT_EQ(c.points[1].y(), 0.5f);
  EXPECT_FALSE(c.has_intensity());
  ReadOptions raw;
  raw.convert_3dtk_frame = false;
  EXPECT_FLOAT_EQ(read_cloud(p, raw).points[0].x(), 100.0f);
}

TEST(Uos, CrLfAndCommentsAndFourthColumn) {
  TempDir d;
  const auto p = write_text(d / "a.xyz", "# comment\r\n1 2 3 0.5\r\n\r\n4 5 6 7 8 9\r\n");
  const PointCloud c = read_cloud(p);
  ASSERT_EQ(c.size(), 2u);
  ASSERT_TRUE(c.has_intensity());
  EXPECT_FLOAT_EQ(c.intensity[0], 0.5f);
  EXPECT_FLOAT_EQ(c.intensity[1], 7.0f);
  EXPECT_FLOAT_EQ(c.points[1].z(), 6.0f);  // xyz is not converted
}

TEST(Uos, BadInputNamesLine) {
  TempDir d;
  const auto p = write_text(d / "bad.3d", "1 2 3\n4 5 6\n7 abc 9\n");
  expect_parse_error([&] { read_cloud(p); }, W::kLine, 3, "bad.3d", "abc");
  const auto q = write_text(d / "short.3d", "1 2 3\n4 5\n");
  expect_parse_error([&] { read_cloud(q); }, W::kLine, 2, "short.3d");
  const auto e = write_text(d / "empty.3d", "");
  expect_parse_error([&] { read_cloud(e); }, W::kLine, 1, "empty.3d", "empty");
  const auto h = write_text(d / "header_only.3d", "360 x 225\n");
  expect_parse_error([&] { read_cloud(h); }, W::kLine, 1, "header_only.3d", "no points");
  const auto i = write_text(d / "int.xyz", "1 2 3 4\n1 2 3\n");
  expect_parse_error([&] { read_cloud(i); }, W::kLine, 2, "int.xyz", "intensity");
  expect_parse_error([&] { read_cloud(d / "missing.3d"); }, W::kNone, 0, "missing.3d");
}

TEST(Filters, EachRuleCountedOnce) {
  TempDir d;
  const auto p = write_text(d / "f.xyz", "0 0 0\nnan 1 1\n1 inf 0\n0.1 0 0\n3 0 0\n20 0 0\n");
  ReadOptions o;
  o.drop_zero = true;
  o.drop_non_finite = true;
  o.min_range = 0.5;
  o.max_range = 10;
  ReadStats st;
  const PointCloud c = read_cloud(p, o, &st);
  ASSERT_EQ(c.size(), 1u);
  EXPECT_FLOAT_EQ(c.points[0].x(), 3.0f);
  EXPECT_EQ(st.read, 6u);
  EXPECT_EQ(st.dropped_zero, 1u);
  EXPECT_EQ(st.dropped_non_finite, 2u);
  EXPECT_EQ(st.dropped_range, 2u);
  EXPECT_EQ(st.dropped(), 5u);
  // Without filters everything stays.
  ReadStats all;
  EXPECT_EQ(read_cloud(p, {}, &all).size(), 6u);
  EXPECT_EQ(all.dropped(), 0u);
}

TEST(Filters, ValidateRefusesBadRanges) {
  ReadOptions o;
  o.min_range = -1;
  EXPECT_THROW(o.validate(), InvalidArgument);
  o.min_range = 5;
  o.max_range = 2;
  EXPECT_THROW(o.validate(), InvalidArgument);
  o.max_range = 0;
  EXPECT_NO_THROW(o.validate());
}

TEST(Pose3dtk, EulerDegreesToOurFrame) {
  TempDir d;
  // 90 degrees about 3DTK's y (up) axis and 100 cm forward (z3).
  const auto p = write_text(d / "scan001.pose", "0 0 100\n0 90 0\n");
  const Transform T = read_pose(p);
  EXPECT_NEAR(T.translation().x(), 1.0, 1e-12);
  EXPECT_NEAR(T.translation().y(), 0.0, 1e-12);
  // A rotation about up stays about up (our z), det +1.
  EXPECT_NEAR(T.linear().determinant(), 1.0, 1e-12);
  EXPECT_NEAR(std::abs(T.linear()(2, 2)), 1.0, 1e-12);
  EXPECT_NEAR(rotation_angle(T), std::numbers::pi / 2, 1e-12);
  // Oracle: S·R3·Sᵀ applied to a point equals converting the 3DTK-transformed point.
  const Eigen::Vector3d p3(10, 20, 30);
  const Eigen::Matrix3d R3 = rotation_from_euler_xyz(Eigen::Vector3d(0, std::numbers::pi / 2, 0));
  const Eigen::Vector3d world3 = R3 * p3 + Eigen::Vector3d(0, 0, 100);
  EXPECT_TRUE((T * frame3dtk::point_to_ours(p3)).isApprox(frame3dtk::point_to_ours(world3), 1e-12));
}

TEST(Pose3dtk, WriteReadRoundTripAndErrors) {
  TempDir d;
  Transform T = Transform::Identity();
  T.linear() = rotation_from_rpy(0.1, -0.2, 2.5);
  T.translation() = Eigen::Vector3d(1.5, -2.25, 0.125);
  write_pose_3dtk(d / "a.pose", T);
  const Transform R = read_pose(d / "a.pose");
  EXPECT_LT(pose_diff(R, T), 1e-12);
  const auto bad = write_text(d / "bad.pose", "1 2 3\n4 x 6\n");
  expect_parse_error([&] { read_pose(bad); }, W::kLine, 2, "bad.pose", "'x'");
  const auto few = write_text(d / "few.pose", "1 2 3\n4 5\n");
  expect_parse_error([&] { read_pose(few); }, W::kLine, 2, "few.pose", "6 numbers");
}

TEST(Frames, ColumnMajorLastLineAndRoundTrip) {
  TempDir d;
  // Column-major: translation in elements 12..14. First identity, then 100 cm along z3.
  const auto p = write_text(d / "scan000.frames",
                            "1 0 0 0 0 1 0 0 0 0 1 0 0 0 0 1 2\n"
                            "1 0 0 0 0 1 0 0 0 0 1 0 0 0 100 1 1\n");
  const auto F = read_frames(p);
  ASSERT_EQ(F.size(), 2u);
  EXPECT_EQ(F[0].type, 2);
  EXPECT_EQ(F[1].type, 1);
  EXPECT_LT(pose_diff(F[0].T_ours, Transform::Identity()), 1e-12);
  EXPECT_NEAR(F[1].T_ours.translation().x(), 1.0, 1e-12);
  EXPECT_NEAR(read_pose(p).translation().x(), 1.0, 1e-12);  // last line

  std::vector<FramesEntry> w = F;
  w[0].T_ours.linear() = rotation_from_rpy(0.3, 0.2, -0.1);
  write_frames(d / "out.frames", w);
  const auto R = read_frames(d / "out.frames");
  ASSERT_EQ(R.size(), 2u);
  EXPECT_LT(pose_diff(R[0].T_ours, w[0].T_ours), 1e-12);
  EXPECT_EQ(R[1].type, 1);

  const auto bad = write_text(d / "bad.frames", "1 0 0 0 0 1 0 0 0 0 1 0 0 0 0 1 2\n1 0 0 0\n");
  expect_parse_error([&] { read_frames(bad); }, W::kLine, 2, "bad.frames", "17 numbers");
  const auto scaled = write_text(d / "scaled.frames", "2 0 0 0 0 2 0 0 0 0 2 0 0 0 0 1 2\n");
  expect_parse_error([&] { read_frames(scaled); }, W::kLine, 1, "scaled.frames", "rigid");
  const auto empty = write_text(d / "empty.frames", "\n");
  expect_parse_error([&] { read_frames(empty); }, W::kLine, 1, "empty.frames");
}

TEST(PoseText, MatrixAndRpy) {
  TempDir d;
  const auto m = write_text(d / "m.txt", "# T_map_scan\n1 0 0 1\n0 1 0 2\n0 0 1 3\n0 0 0 1\n");
  EXPECT_TRUE(read_pose(m).translation().isApprox(Eigen::Vector3d(1, 2, 3)));
  const auto r = write_text(d / "r.txt", "1 2 3 0 0 1.5707963267948966\n");
  const Transform T = read_pose(r);
  EXPECT_NEAR(T.linear()(1, 0), 1.0, 1e-12);  // yaw 90 degrees maps x to y
  const auto bad = write_text(d / "b.txt", "1 2 3 4 5\n");
  expect_parse_error([&] { read_pose(bad); }, W::kLine, 1, "b.txt", "found 5");
}

TEST(Tum, ReadWriteRoundTripAndDetection) {
  TempDir d;
  const auto p = write_text(d / "traj.txt",
                            "# timestamp tx ty tz qx qy qz qw\n"
                            "1.5 1 2 3 0 0 0 1\n"
                            "2.5 4 5 6 0 0 0.7071067811865476 0.7071067811865476\n");
  const Trajectory t = read_trajectory(p);
  ASSERT_EQ(t.size(), 2u);
  EXPECT_DOUBLE_EQ(t.stamps[1], 2.5);
  EXPECT_NEAR(t.poses[1].linear()(1, 0), 1.0, 1e-12);
  EXPECT_TRUE(t.names.empty());
  write_tum(d / "out.txt", t);
  TrajectoryFormat kind;
  const Trajectory r = parse_trajectory(rescuemap::testing::read_all(d / "out.txt"), "out.txt", &kind);
  EXPECT_EQ(kind, TrajectoryFormat::kTum);
  ASSERT_EQ(r.size(), 2u);
  EXPECT_EQ(r.stamps, t.stamps);
  for (std::size_t i = 0; i < 2; ++i) EXPECT_LT(pose_diff(r.poses[i], t.poses[i]), 1e-14);
}

TEST(Kitti, ReadWriteRoundTrip) {
  TempDir d;
  Trajectory t;
  for (int i = 0; i < 3; ++i) {
    Transform T = Transform::Identity();
    T.linear() = rotation_from_rpy(0.01 * i, 0.02 * i, 0.3 * i);
    T.translation() = Eigen::Vector3d(i, -i, 0.5 * i);
    t.poses.push_back(T);
  }
  write_kitti(d / "poses.txt", t);
  TrajectoryFormat kind;
  const Trajectory r = parse_trajectory(rescuemap::testing::read_all(d / "poses.txt"), "poses.txt", &kind);
  EXPECT_EQ(kind, TrajectoryFormat::kKitti);
  ASSERT_EQ(r.size(), 3u);
  for (int i = 0; i < 3; ++i) {
    EXPECT_LT(pose_diff(r.poses[static_cast<std::size_t>(i)], t.poses[static_cast<std::size_t>(i)]), 1e-14);
    EXPECT_DOUBLE_EQ(r.stamps[static_cast<std::size_t>(i)], i);
  }
}

TEST(Trajectory, BadInput) {
  TempDir d;
  const auto a = write_text(d / "a.txt", "1 2 3 4 5\n");
  expect_parse_error([&] { read_trajectory(a); }, W::kLine, 1, "a.txt", "cannot tell");
  const auto b = write_text(d / "b.txt", "1 0 0 0 0 0 0 1\n2 0 0 0 0 0 0\n");
  expect_parse_error([&] { read_trajectory(b); }, W::kLine, 2, "b.txt", "8 numbers");
  const auto c = write_text(d / "c.txt", "1 0 0 0 0 0 0 0\n");
  expect_parse_error([&] { read_trajectory(c); }, W::kLine, 1, "c.txt", "zero length");
  const auto e = write_text(d / "e.txt", "# only a comment\n");
  expect_parse_error([&] { read_trajectory(e); }, W::kLine, 1, "e.txt", "no poses");
  const auto f = write_text(d / "bun.conf", "camera 1 2 3 0 0 0 1\nbmesh x.ply 0 0 0 0 0 0\n");
  expect_parse_error([&] { read_trajectory(f); }, W::kLine, 2, "bun.conf", "7 numbers");
}

TEST(BunConf, WriteReadRoundTrip) {
  TempDir d;
  Trajectory t;
  t.names = {"a.ply", "b.ply"};
  for (int i = 0; i < 2; ++i) {
    Transform T = Transform::Identity();
    T.linear() = rotation_from_rpy(0.4 * i, -0.1, 0.2);
    T.translation() = Eigen::Vector3d(0.01 * i, 0.02, -0.03);
    t.poses.push_back(T);
  }
  write_bun_conf(d / "x.conf", t);
  const Trajectory r = read_trajectory(d / "x.conf");
  ASSERT_EQ(r.size(), 2u);
  EXPECT_EQ(r.names, t.names);
  for (std::size_t i = 0; i < 2; ++i) EXPECT_LT(pose_diff(r.poses[i], t.poses[i]), 1e-12);
}
