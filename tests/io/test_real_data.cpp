// The readers on the real third-party files in ../shared/data: exact counts and
// the numbers the data README derives.

#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <fstream>
#include <numbers>

#include "common/test_data.hpp"
#include "io_test_util.hpp"
#include "rescuemap/core/frame_3dtk.hpp"
#include "rescuemap/io/cloud_io.hpp"
#include "rescuemap/io/pose_io.hpp"
#include "rescuemap/io/scan_directory.hpp"
#include "rescuemap/io/trajectory_io.hpp"

using namespace rescuemap;
using rescuemap::testing::pose_diff;
using rescuemap::testing::data_dir;

TEST(RealData, Bun000PlyHasExactVertexCountAndSkipsRangeGrid) {
  REQUIRE_DATA("stanford_bunny/bun000.ply");
  ReadStats st;
  const PointCloud c = read_cloud(data_dir() / "stanford_bunny/bun000.ply", {}, &st);
  EXPECT_EQ(c.size(), 40256u);
  EXPECT_EQ(st.read, 40256u);
  EXPECT_EQ(st.format, CloudFormat::kPly);
  // The bunny is about 0.18 m across and stays in metres (no 3DTK conversion for PLY).
  const BoundingBox bb = bounding_box(c);
  EXPECT_LT((bb.max - bb.min).maxCoeff(), 0.25);
  EXPECT_GT((bb.max - bb.min).maxCoeff(), 0.10);
}

TEST(RealData, AllBunnyScansAddUpToStanfordsTotal) {
  REQUIRE_DATA("stanford_bunny/bun.conf");
  const std::pair<const char*, std::size_t> scans[] = {
      {"bun000", 40256}, {"bun045", 40097}, {"bun090", 30379}, {"bun180", 40251}, {"bun270", 31701},
      {"bun315", 35336}, {"chin", 37738},   {"ear_back", 32193}, {"top2", 38298}, {"top3", 36023}};
  std::size_t total = 0;
  for (const auto& [name, n] : scans) {
    const PointCloud c = read_cloud(data_dir() / "stanford_bunny" / (std::string(name) + ".ply"));
    EXPECT_EQ(c.size(), n) << name;
    total += c.size();
  }
  EXPECT_EQ(total, 362272u);
}

TEST(RealData, Every3dtkDatScanHas81360Points) {
  REQUIRE_DATA("3dtk_dat/scan000.3d");
  for (int i = 0; i < 3; ++i) {
    char name[32];
    std::snprintf(name, sizeof(name), "3dtk_dat/scan%03d.3d", i);
    ReadStats st;
    const PointCloud c = read_cloud(data_dir() / name, {}, &st);
    EXPECT_EQ(c.size(), 81360u) << name;
    EXPECT_EQ(st.format, CloudFormat::kUos);
  }
}

TEST(RealData, Scan000IsConvertedToMetresForwardHalfSpace) {
  REQUIRE_DATA("3dtk_dat/scan000.3d");
  const PointCloud ours = read_cloud(data_dir() / "3dtk_dat/scan000.3d");
  ReadOptions raw_opt;
  raw_opt.convert_3dtk_frame = false;
  const PointCloud raw = read_cloud(data_dir() / "3dtk_dat/scan000.3d", raw_opt);
  ASSERT_EQ(ours.size(), raw.size());
  // First line of the file is "10.1 0 0" (cm, 3DTK): x3 = 10.1 -> our y = -0.101.
  EXPECT_FLOAT_EQ(raw.points[0].x(), 10.1f);
  EXPECT_NEAR(ours.points[0].y(), -0.101f, 1e-6);
  EXPECT_NEAR(ours.points[0].x(), 0.0f, 1e-7);
  // Every 3DTK point has z3 >= 0 (forward half-space), which is our x >= 0.
  for (const auto& p : ours.points) ASSERT_GE(p.x(), -1e-6f);
  // Max range about 32.76 m.
  double max_r = 0;
  for (const auto& p : ours.points) max_r = std::max(max_r, static_cast<double>(p.norm()));
  EXPECT_NEAR(max_r, 32.76, 0.1);
}

TEST(RealData, RangeFilterOnScan000CountsDrops) {
  REQUIRE_DATA("3dtk_dat/scan000.3d");
  ReadOptions o;
  o.min_range = 0.48;
  o.max_range = 30.0;
  ReadStats st;
  const PointCloud c = read_cloud(data_dir() / "3dtk_dat/scan000.3d", o, &st);
  EXPECT_EQ(st.read, 81360u);
  EXPECT_EQ(c.size() + st.dropped(), 81360u);
  EXPECT_EQ(st.dropped(), st.dropped_range);
  // README: about 1.8 % at max range and 2.8 % below 48 cm.
  const double frac = static_cast<double>(st.dropped_range) / 81360.0;
  EXPECT_GT(frac, 0.03);
  EXPECT_LT(frac, 0.07);
  for (const auto& p : c.points) {
    ASSERT_GE(p.cast<double>().norm(), 0.48 - 1e-9);
    ASSERT_LE(p.cast<double>().norm(), 30.0 + 1e-9);
  }
}

TEST(RealData, Hannover1ScansAddUpTo1041333) {
  REQUIRE_DATA("hannover1_scans000-065/scan065.asc");
  const auto scans = list_scan_directory(data_dir() / "hannover1_scans000-065");
  ASSERT_EQ(scans.size(), 66u);
  std::size_t total = 0, lo = SIZE_MAX, hi = 0;
  for (std::size_t i = 0; i < scans.size(); ++i) {
    EXPECT_EQ(scans[i].number, static_cast<int>(i));
    EXPECT_FALSE(scans[i].pose.empty());
    const std::size_t n = read_cloud(scans[i].cloud).size();
    total += n;
    lo = std::min(lo, n);
    hi = std::max(hi, n);
  }
  EXPECT_EQ(total, 1041333u);
  EXPECT_EQ(lo, 12766u);
  EXPECT_EQ(hi, 21700u);
}

TEST(RealData, ScanDirectoryStartEndInclusive) {
  REQUIRE_DATA("hannover1_scans000-065/scan065.asc");
  const auto scans = list_scan_directory(data_dir() / "hannover1_scans000-065", 10, 12);
  ASSERT_EQ(scans.size(), 3u);
  EXPECT_EQ(scans.front().number, 10);
  EXPECT_EQ(scans.back().number, 12);
  EXPECT_EQ(scans[1].cloud.filename(), "scan011.asc");
  EXPECT_EQ(scans[1].pose.filename(), "scan011.pose");
  EXPECT_TRUE(scans[1].frames.empty());
  EXPECT_THROW(list_scan_directory(data_dir() / "hannover1_scans000-065", 100, 200), ParseError);
}

TEST(RealData, Hannover1PoseIsOdometryYawOnly) {
  REQUIRE_DATA("hannover1_scans000-065/scan010.pose");
  const Transform T = read_pose(data_dir() / "hannover1_scans000-065/scan010.pose");
  // 3DTK yaw about its y (up) axis becomes a rotation about our z: no roll/pitch.
  EXPECT_NEAR(T.linear()(2, 2), 1.0, 1e-9);
  EXPECT_NEAR(T.translation().z(), 0.0, 1e-9);
}

TEST(RealData, FramesFirstLineEqualsPoseForScans000And002) {
  REQUIRE_DATA("3dtk_dat/reference_frames_2009/scan002.frames");
  for (int i : {0, 2}) {
    char pose[64], frames[96];
    std::snprintf(pose, sizeof(pose), "3dtk_dat/scan%03d.pose", i);
    std::snprintf(frames, sizeof(frames), "3dtk_dat/reference_frames_2009/scan%03d.frames", i);
    const Transform P = read_pose(data_dir() / pose);
    const auto F = read_frames(data_dir() / frames);
    ASSERT_GE(F.size(), 2u);
    const Transform D = P.inverse() * F.front().T_ours;
    EXPECT_LT(rotation_angle(D), 1e-5) << i;
    EXPECT_LT(translation_norm(D), 1e-5) << i;
  }
}

TEST(RealData, FramesLastLineIsCloseToPose) {
  REQUIRE_DATA("3dtk_dat/reference_frames_2009/scan002.frames");
  // README: last line differs from .pose by 0.0 / 0.7 / 0.8 degrees and 0 / 1.7 / 0.4 cm.
  const double deg[3] = {0.0, 0.7, 0.8}, cm[3] = {0.0, 1.7, 0.4};
  for (int i = 0; i < 3; ++i) {
    char pose[64], frames[96];
    std::snprintf(pose, sizeof(pose), "3dtk_dat/scan%03d.pose", i);
    std::snprintf(frames, sizeof(frames), "3dtk_dat/reference_frames_2009/scan%03d.frames", i);
    const Transform P = read_pose(data_dir() / pose);
    const Transform L = read_pose(data_dir() / frames);  // .frames: the last line
    EXPECT_LT(pose_diff(L, read_frames(data_dir() / frames).back().T_ours), 1e-12);
    const Transform D = P.inverse() * L;
    EXPECT_NEAR(rotation_angle(D) * 180.0 / std::numbers::pi, deg[i], 0.1) << i;
    EXPECT_NEAR((P.translation() - L.translation()).norm() * 100.0, cm[i], 0.1) << i;
  }
}

TEST(RealData, Scan001PoseMovesForward) {
  REQUIRE_DATA("3dtk_dat/scan001.pose");
  // README: the robot advances about 157 cm along 3DTK z, which is our x.
  const Transform T = read_pose(data_dir() / "3dtk_dat/scan001.pose");
  EXPECT_NEAR(T.translation().x(), 1.57, 0.05);
  EXPECT_LT(std::abs(T.translation().z()), 0.2);
  EXPECT_LT(rotation_angle(T) * 180.0 / std::numbers::pi, 2.0);
}

TEST(RealData, BunConfGivesReadmeMatrices) {
  REQUIRE_DATA("stanford_bunny/bun.conf");
  TrajectoryFormat kind;
  const std::string text = rescuemap::testing::read_all(data_dir() / "stanford_bunny/bun.conf");
  const Trajectory t = parse_trajectory(text, "bun.conf", &kind);
  EXPECT_EQ(kind, TrajectoryFormat::kBunConf);
  ASSERT_EQ(t.size(), 10u);
  EXPECT_EQ(t.names[0], "bun000.ply");
  EXPECT_LT(pose_diff(t.poses[0], Transform::Identity()), 1e-12);
  // From ../shared/data/README.md (3x4 row-major, 6 decimals).
  const std::pair<std::size_t, std::array<double, 12>> expected[] = {
      {1, {0.826351, -0.010600, 0.563056, -0.052021, 0.004137, 0.999910, 0.012754, -0.000384, -0.563141, -0.008210,
           0.826320, -0.010922}},
      {5, {0.945808, 0.014739, 0.324391, -0.053013, -0.221924, -0.699934, 0.678853, 0.138516, 0.237058, -0.714055,
           -0.658733, 0.099036}},
      {9, {-0.806631, 0.331908, 0.489064, -0.082938, 0.081849, 0.882196, -0.463715, 0.035308, -0.585361, -0.334018,
           -0.738773, 0.071154}},
  };
  const char* names[] = {"", "bun045.ply", "", "", "", "top2.ply", "", "", "", "ear_back.ply"};
  for (const auto& [i, m] : expected) {
    EXPECT_EQ(t.names[i], names[i]);
    for (int k = 0; k < 12; ++k) EXPECT_NEAR(t.poses[i].matrix()(k / 4, k % 4), m[static_cast<std::size_t>(k)], 2e-6) << i << "," << k;
  }
  // bun045 -> bun000 is a rotation of 34.28 degrees.
  EXPECT_NEAR(rotation_angle(t.poses[1]) * 180.0 / std::numbers::pi, 34.28, 0.01);
}

TEST(RealData, PclDownsampledPcdV5AndV7) {
  REQUIRE_DATA("stanford_bunny/pcl_test_downsampled/bun4.pcd");
  const PointCloud b0 = read_cloud(data_dir() / "stanford_bunny/pcl_test_downsampled/bun0.pcd");
  const PointCloud b4 = read_cloud(data_dir() / "stanford_bunny/pcl_test_downsampled/bun4.pcd");
  EXPECT_EQ(b0.size(), 397u);
  EXPECT_EQ(b4.size(), 361u);
  EXPECT_TRUE(b0.has_normals());
  EXPECT_FALSE(b4.has_normals());
  EXPECT_FLOAT_EQ(b0.points[0].x(), 0.0054215998f);
  EXPECT_FLOAT_EQ(b0.normals[0].z(), -0.87609947f);
  EXPECT_FLOAT_EQ(b4.points[1].y(), 0.12201f);
}
