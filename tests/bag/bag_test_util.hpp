#pragma once
// Shared by the bag tests: the synthetic recording every fixture writer produces
// (write_ros1_bag.py synthetic, gen_mcap.mjs, write_synthetic_db3 below) and its
// expected scans and poses.

#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <string>

#include <Eigen/Geometry>

#include "bag/ros_serializer.hpp"
#include "common/temp_dir.hpp"
#include "rescuemap/io/bag/bag_scan_source.hpp"

namespace rescuemap::testing {

inline constexpr double kSynT0 = 1000.0;
inline const double kSynCloudT[3] = {0.25, 0.55, 0.85};

inline std::filesystem::path fixtures_dir() { return std::filesystem::path(RESCUEMAP_SOURCE_DIR) / "tests/bag/fixtures"; }

// Runs Debian's python3-rosbag writer (an independent ROS 1 writer); fails the test if it is missing.
inline std::filesystem::path write_ros1_fixture(const TempDir& dir, const std::string& args, const std::string& name) {
  const std::filesystem::path out = dir / name;
  const std::string cmd = "/usr/bin/python3 " + (fixtures_dir() / "write_ros1_bag.py").string() + " " + args + " " +
                          out.string() + " 2>&1";
  const int rc = std::system(cmd.c_str());
  EXPECT_EQ(rc, 0) << cmd << " (needs python3-rosbag: scripts/install-deps.sh --test)";
  return out;
}

inline Transform yaw_pose(double x, double y, double z, double yaw) {
  Transform T = Transform::Identity();
  T.linear() = Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  T.translation() = Eigen::Vector3d(x, y, z);
  return T;
}

// T_odom_velodyne at t seconds after T0: odometry x = 0.2 t, yaw = 0.1 t, then the static mount.
inline Transform synthetic_T_odom_sensor(double t) {
  return yaw_pose(0.2 * t, 0, 0, 0.1 * t) * yaw_pose(0.1, 0, 0.5, M_PI / 2);
}

inline double max_abs_diff(const Transform& a, const Transform& b) {
  double m = 0;
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c) m = std::max(m, std::abs(a.matrix()(r, c) - b.matrix()(r, c)));
  return m;
}

inline void expect_synthetic_scans(const BagScanSet& set, bool f64 = false) {
  ASSERT_EQ(set.scans.size(), 3u);
  EXPECT_EQ(set.kind, "pointcloud2");
  EXPECT_EQ(set.scan_topic, "/points");
  EXPECT_EQ(set.sensor_frame, "velodyne");
  EXPECT_EQ(set.base_frame, "base_link");
  EXPECT_EQ(set.dropped_points, 3u);
  for (int s = 0; s < 3; ++s) {
    const BagScan& b = set.scans[s];
    EXPECT_NEAR(b.stamp, kSynT0 + kSynCloudT[s], 1e-6);
    EXPECT_EQ(b.frame_id, "velodyne");
    ASSERT_EQ(b.cloud.size(), 49u);
    for (int i = 0, k = 0; i < 50; ++i) {
      if (i == 7) continue;
      const Point3f want(static_cast<float>(0.1 * i + s), static_cast<float>(0.02 * i), static_cast<float>(1.0 - 0.01 * i));
      EXPECT_EQ(b.cloud.points[k], want) << "scan " << s << " point " << i << (f64 ? " (float64)" : "");
      ++k;
    }
    EXPECT_LT(max_abs_diff(b.T_odom_scan, synthetic_T_odom_sensor(kSynCloudT[s])), 1e-9) << "scan " << s;
  }
}

// The synthetic recording as a rosbag2 sqlite3 file, CDR in either byte order.
inline std::filesystem::path write_synthetic_db3(const TempDir& dir, RosSerializer::Kind kind, const std::string& name,
                                                 bool with_static_tf = true, bool backwards = false) {
  const std::filesystem::path bagdir = dir / name;
  std::filesystem::create_directories(bagdir);
  std::vector<Db3Message> msgs;
  const std::int64_t t0 = static_cast<std::int64_t>(kSynT0 * 1e9);
  const double qs[4] = {0, 0, std::sin(M_PI / 4), std::cos(M_PI / 4)};
  if (with_static_tf) msgs.push_back({4, t0, tf_message(kind, {{t0, "base_link", "velodyne", {0.1, 0, 0.5}, {qs[0], qs[1], qs[2], qs[3]}}})});
  for (int k = 0; k <= 20; ++k) {
    const std::int64_t t = t0 + 50000000ll * k;
    const double x = 0.2 * k * 0.05, yaw = 0.1 * k * 0.05;
    const double p[3] = {x, 0, 0};
    const double q[4] = {0, 0, std::sin(yaw / 2), std::cos(yaw / 2)};
    msgs.push_back({2, t, odometry(kind, t, "odom", "base_link", p, q)});
  }
  for (int s = 0; s < 3; ++s) {
    CloudSpec c;
    for (int i = 0; i < 50; ++i)
      c.points.push_back(i == 7 ? std::array<double, 3>{NAN, NAN, NAN}
                                : std::array<double, 3>{static_cast<float>(0.1 * i + s), static_cast<float>(0.02 * i),
                                                        static_cast<float>(1.0 - 0.01 * i)});
    c.big_endian = kind == RosSerializer::Kind::kCdrBe;
    c.pad = 4;
    const int ss = backwards ? 2 - s : s;
    const std::int64_t t = t0 + static_cast<std::int64_t>(std::llround(kSynCloudT[ss] * 1e9));
    // Receive times stay increasing while the header stamps go backwards: a sensor clock jump.
    msgs.push_back({1, t0 + static_cast<std::int64_t>(std::llround(kSynCloudT[s] * 1e9)), point_cloud2(kind, t, "velodyne", c)});
  }
  write_db3(bagdir / (name + "_0.db3"),
            {{1, "/points", "sensor_msgs/msg/PointCloud2"}, {2, "/odom", "nav_msgs/msg/Odometry"},
             {3, "/tf", "tf2_msgs/msg/TFMessage"}, {4, "/tf_static", "tf2_msgs/msg/TFMessage"}},
            msgs);
  std::FILE* f = std::fopen((bagdir / "metadata.yaml").c_str(), "w");
  std::fprintf(f, "rosbag2_bagfile_information:\n  version: 5\n  storage_identifier: sqlite3\n"
                  "  relative_file_paths:\n    - %s_0.db3\n  compression_format: \"\"\n  compression_mode: \"\"\n",
               name.c_str());
  std::fclose(f);
  return bagdir;
}

}  // namespace rescuemap::testing
