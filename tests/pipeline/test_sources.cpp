// Scan sources (pipeline/sources.hpp): the one pose rule, the load options, the
// run origin of georeferenced clouds, recordings, and the session's error kinds.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "common/temp_dir.hpp"
#include "rescuemap/core/error.hpp"
#include "rescuemap/io/cloud_io.hpp"
#include "rescuemap/io/dump.hpp"
#include "rescuemap/io/pose_io.hpp"
#include "rescuemap/io/trajectory_io.hpp"
#include "rescuemap/pipeline/map_builder.hpp"
#include "rescuemap/pipeline/mapping_session.hpp"
#include "rescuemap/pipeline/origin_shift.hpp"
#include "rescuemap/pipeline/sources.hpp"

using namespace rescuemap;
using namespace rescuemap::pipeline;
using rescuemap::testing::TempDir;
namespace fs = std::filesystem;

namespace {

// Largest entry of the difference (Transform::isApprox trips a GCC 12 false -Wuninitialized with AVX-512).
bool near(const Transform& a, const Transform& b, double tol = 1e-9) {
  return (a.matrix() - b.matrix()).cwiseAbs().maxCoeff() <= tol;
}

Transform moved(double x, double yaw_deg = 0.0) {
  Transform T = Transform::Identity();
  T.linear() = Eigen::AngleAxisd(yaw_deg * M_PI / 180.0, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  T.translation() = Eigen::Vector3d(x, 0.5 * x, 0.1);
  return T;
}

PointCloud small_cloud(float tag, int n = 5) {
  PointCloud c;
  for (int i = 0; i < n; ++i) c.points.emplace_back(tag, static_cast<float>(i), 1.0f);
  return c;
}

// scan000..scan{n-1}.ply, the k-th cloud's first coordinate = k.
void write_scans(const fs::path& dir, int n, int first = 0) {
  fs::create_directories(dir);
  for (int k = first; k < first + n; ++k) {
    char name[32];
    std::snprintf(name, sizeof name, "scan%03d.ply", k);
    write_cloud(dir / name, small_cloud(static_cast<float>(k)));
  }
}

void write_tum_file(const fs::path& f, const std::vector<double>& stamps) {
  Trajectory t;
  for (double s : stamps) {
    t.stamps.push_back(s);
    t.poses.push_back(moved(s));
  }
  write_tum(f, t);
}

std::vector<SourceScan> all(const fs::path& dir, const SourceOptions& o = {}) {
  auto src = open_scan_source(dir, o);
  return read_all(*src);
}

}  // namespace

TEST(ScanSources, PoseFileRuleDependsOnWhatThePoseIsFor) {
  TempDir tmp("src_rule");
  write_scans(tmp.path(), 3);
  write_pose_3dtk(tmp / "scan000.pose", moved(1.0));
  write_frames(tmp / "scan000.frames", {FramesEntry{moved(7.0), 1}, FramesEntry{moved(2.0), 1}});
  write_frames(tmp / "scan001.frames", {FramesEntry{moved(3.0), 1}});
  // scan002: no pose file -> identity, unless poses are required.
  SourceOptions odo;
  std::vector<SourceScan> s = all(tmp.path(), odo);
  ASSERT_EQ(s.size(), 3u);
  EXPECT_TRUE(near(s[0].input.T_odom_scan, moved(1.0), 1e-6));  // .pose first
  EXPECT_TRUE(near(s[1].input.T_odom_scan, moved(3.0), 1e-6));  // else the last .frames line
  EXPECT_TRUE(near(s[2].input.T_odom_scan, Transform::Identity()));
  EXPECT_EQ(s[1].name, "scan001");
  EXPECT_EQ(s[2].number, 2);
  SourceOptions reg;
  reg.pose_rule = PoseRule::kRegistered;
  s = all(tmp.path(), reg);
  EXPECT_TRUE(near(s[0].input.T_odom_scan, moved(2.0), 1e-6));  // the last line of .frames
  reg.require_poses = true;
  EXPECT_THROW(all(tmp.path(), reg), ParseError);
  SourceOptions none;
  none.ignore_poses = true;
  s = all(tmp.path(), none);
  EXPECT_TRUE(near(s[0].input.T_odom_scan, Transform::Identity()));
}

// The listing the sources read (and `rescuemap info` shows): the same scans and poses
// as the source, and which file each pose came from.
TEST(ScanSources, DirectoryListingIsWhatTheSourceReads) {
  TempDir tmp("src_list");
  write_scans(tmp.path(), 3);
  write_pose_3dtk(tmp / "scan000.pose", moved(1.0));
  write_frames(tmp / "scan000.frames", {FramesEntry{moved(7.0), 1}, FramesEntry{moved(2.0), 1}});
  write_frames(tmp / "scan001.frames", {FramesEntry{moved(3.0), 1}});
  for (const PoseRule rule : {PoseRule::kOdometry, PoseRule::kRegistered}) {
    SourceOptions o;
    o.pose_rule = rule;
    const std::vector<DirectoryScan> list = list_directory_scans(tmp.path(), o);
    const std::vector<SourceScan> read = all(tmp.path(), o);
    ASSERT_EQ(list.size(), read.size());
    for (std::size_t i = 0; i < list.size(); ++i) {
      EXPECT_EQ(list[i].number, read[i].number);
      EXPECT_EQ(list[i].name, read[i].name);
      EXPECT_TRUE(near(list[i].T_odom_scan, read[i].input.T_odom_scan));
    }
    EXPECT_EQ(list[0].pose_file.filename(), rule == PoseRule::kOdometry ? "scan000.pose" : "scan000.frames");
    EXPECT_EQ(list[1].pose_file.filename(), "scan001.frames");
    EXPECT_TRUE(list[2].pose_file.empty());  // identity
    EXPECT_EQ(list[2].cloud.filename(), "scan002.ply");
  }
  SourceOptions ranged;
  ranged.start = 1;
  ranged.poses = tmp / "t.tum";
  write_tum_file(ranged.poses, {0, 1, 2});
  const std::vector<DirectoryScan> by_traj = list_directory_scans(tmp.path(), ranged);
  ASSERT_EQ(by_traj.size(), 2u);
  EXPECT_EQ(by_traj[0].number, 1);
  EXPECT_EQ(by_traj[0].pose_file, ranged.poses);
  EXPECT_TRUE(near(by_traj[0].T_odom_scan, moved(1.0), 1e-6));  // the pose stamped 1
}

TEST(ScanSources, TrajectoryByScanNumberByNameTimeOrByOrderElseRefused) {
  TempDir tmp("src_traj");
  write_scans(tmp / "d", 3, 10);  // scans 10, 11, 12
  // Stamps are the scan numbers: by number, whatever the line order.
  write_tum_file(tmp / "numbers.tum", {12, 10, 11});
  SourceOptions o;
  o.poses = tmp / "numbers.tum";
  std::vector<SourceScan> s = all(tmp / "d", o);
  ASSERT_EQ(s.size(), 3u);
  for (const SourceScan& x : s) EXPECT_TRUE(near(x.input.T_odom_scan, moved(x.number), 1e-6)) << x.number;
  EXPECT_DOUBLE_EQ(s[0].input.stamp, 10.0);
  // Real stamps, as many poses as scans: the i-th pose to the i-th scan, with its stamp.
  write_tum_file(tmp / "order.tum", {100.5, 101.5, 102.5});
  o.poses = tmp / "order.tum";
  s = all(tmp / "d", o);
  EXPECT_TRUE(near(s[2].input.T_odom_scan, moved(102.5), 1e-6));
  EXPECT_DOUBLE_EQ(s[2].input.stamp, 102.5);
  // Neither stamps nor counts fit: refused, naming the trajectory (no pairing by guess).
  write_tum_file(tmp / "other.tum", {0.5, 1.5, 2.5, 3.5});
  o.poses = tmp / "other.tum";
  try {
    all(tmp / "d", o);
    ADD_FAILURE() << "expected a ParseError";
  } catch (const ParseError& e) {
    EXPECT_NE(std::string(e.what()).find("other.tum"), std::string::npos) << e.what();
  }
  // Time-stamped names (ROS pointcloud_to_pcd) take the pose of their time, also when the
  // trajectory covers more than the selection.
  fs::create_directories(tmp / "t");
  for (const char* n : {"1700000000.250000.pcd", "1700000001.750000.pcd"}) write_cloud(tmp / "t" / n, small_cloud(1));
  write_tum_file(tmp / "times.tum", {1699999999.0, 1700000000.25, 1700000001.0, 1700000001.75});
  SourceOptions t;
  t.poses = tmp / "times.tum";
  s = all(tmp / "t", t);
  ASSERT_EQ(s.size(), 2u);
  EXPECT_NEAR(s[1].input.T_odom_scan.translation().x(), 1700000001.75, 1e-3);  // the pose of line 4
  EXPECT_NEAR(s[0].input.T_odom_scan.translation().x(), 1700000000.25, 1e-3);  // line 2
  EXPECT_DOUBLE_EQ(s[1].input.stamp, 1700000001.75);
  // start/end select scan numbers, max_scans cuts the rest.
  o.poses = tmp / "numbers.tum";
  o.start = 11;
  o.max_scans = 1;
  s = all(tmp / "d", o);
  ASSERT_EQ(s.size(), 1u);
  EXPECT_EQ(s[0].number, 11);
}

TEST(ScanSources, LoadOptionsDropZerosFarPointsAndRanges) {
  TempDir tmp("src_load");
  PointCloud c;
  c.points = {{0, 0, 0}, {1, 0, 0}, {5, 0, 0}, {2e6f, 0, 0}, {0, 0, 0}};
  write_cloud(tmp / "scan000.ply", c);
  SourceOptions o;
  o.load.print_warnings = false;
  std::vector<SourceScan> s = all(tmp.path(), o);
  ASSERT_EQ(s.size(), 1u);
  EXPECT_EQ(s[0].input.cloud.size(), 2u);  // (0,0,0) twice and 2000 km dropped
  o.load.max_range = 3.0;
  EXPECT_EQ(all(tmp.path(), o)[0].input.cloud.size(), 1u);
  o.load.drop_zero = false;
  o.load.max_range = 0.0;
  EXPECT_EQ(all(tmp.path(), o)[0].input.cloud.size(), 4u);
  o.load.min_range = 2.0;
  o.load.max_range = 1.0;
  EXPECT_THROW(all(tmp.path(), o), InvalidArgument);
}

// A georeferenced run (UTM-like coordinates in double): the source subtracts one run origin,
// the first scan's, from every cloud and conjugates every pose; shifting back is exact.
TEST(ScanSources, GeoreferencedCloudsGetOneRunOriginAndExactPoses) {
  TempDir tmp("src_geo");
  const Eigen::Vector3d utm(552345.25, 5804321.5, 61.0);
  for (int k = 0; k < 2; ++k) {
    PreciseCloud pc;
    for (int i = 0; i < 50; ++i) pc.xyz.push_back(utm + Eigen::Vector3d(k + 0.001 * i, 0.25 * i, 0.5));
    pc.cloud.points.resize(pc.xyz.size(), Point3f::Zero());
    char name[32];
    std::snprintf(name, sizeof name, "scan%03d.pcd", k);
    write_cloud(tmp / name, pc);
  }
  write_pose_3dtk(tmp / "scan001.pose", moved(0.3, 2.0));
  auto src = open_scan_source(tmp.path());
  std::vector<SourceScan> s = read_all(*src);
  ASSERT_EQ(s.size(), 2u);
  const Eigen::Vector3d o = src->origin();
  EXPECT_GT(o.norm(), 5e6);
  EXPECT_EQ(o, o.array().round().matrix());  // whole metres
  // Points near zero in float, exact to the float's resolution there.
  const Eigen::Vector3d want = utm + Eigen::Vector3d(1 + 0.001 * 7, 0.25 * 7, 0.5) - o;
  EXPECT_LT((s[1].input.cloud.points[7].cast<double>() - want).norm(), 1e-5);
  // Poses: T' = Tr(-o) T Tr(o), and back exactly.
  const Transform back = shift_pose_out_of_origin(s[1].input.T_odom_scan, o);
  EXPECT_LT((back.matrix() - moved(0.3, 2.0).matrix()).cwiseAbs().maxCoeff(), 1e-9);
  // The conjugate moves the shifted points as T moves the file's points.
  const Eigen::Vector3d p_file = utm + Eigen::Vector3d(1, 0, 0.5);
  EXPECT_LT(((s[1].input.T_odom_scan * (p_file - o) + o) - moved(0.3, 2.0) * p_file).norm(), 1e-6);
  // Without the shift the same run stays in the file's frame.
  SourceOptions off;
  off.load.shift_large_coordinates = false;
  off.load.print_warnings = false;
  auto plain = open_scan_source(tmp.path(), off);
  read_all(*plain);
  EXPECT_TRUE(plain->origin().isZero());
}

TEST(ScanSources, DumpsRawInputsAndErrors) {
  TempDir tmp("src_dump");
  {
    DumpWriter w(tmp / "dump", "strategy: odometry\n");
    for (int k = 0; k < 4; ++k) w.write_scan(DumpScan{k, 10.0 + k, moved(k), small_cloud(static_cast<float>(k))});
    w.close();
  }
  SourceOptions o;
  o.start = 1;
  o.end = 2;
  auto src = open_scan_source(tmp / "dump", o);
  EXPECT_EQ(src->kind(), "dump");
  std::vector<SourceScan> s = read_all(*src);
  ASSERT_EQ(s.size(), 2u);
  EXPECT_EQ(s[0].number, 1);
  EXPECT_EQ(s[1].name, "scan002");
  EXPECT_DOUBLE_EQ(s[1].input.stamp, 12.0);
  // Neither a directory nor a recording: refused naming the path.
  std::ofstream(tmp / "notes.txt") << "hello\n";
  EXPECT_THROW(open_scan_source(tmp / "notes.txt"), ParseError);
  EXPECT_THROW(open_scan_source(tmp / "missing"), ParseError);
  // A chained (resumed) source marks the recovered scans as replays and goes on after them.
  std::vector<DumpScan> rec = {DumpScan{0, 0.0, moved(0), small_cloud(0)}};
  auto chained = make_chained_source(make_memory_source(rec, "recovered"), open_scan_source(tmp / "dump"), 1);
  s = read_all(*chained);
  ASSERT_EQ(s.size(), 4u);
  EXPECT_TRUE(s[0].replay);
  EXPECT_FALSE(s[1].replay);
  EXPECT_EQ(s[1].number, 1);
}

// The session rethrows a stage's failure as what it was, so front ends exit by its kind,
// and a mapper error names the scan.
TEST(ScanSources, SessionRethrowsTheFailureWithTheScanNamed) {
  TempDir tmp("src_session");
  write_scans(tmp.path(), 2);
  std::ofstream(tmp / "scan002.ply") << "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nend_header\n1\n";
  MapperParams mp;
  mp.strategy = Strategy::kOdometry;
  MappingSession session(open_scan_source(tmp.path()), make_mapper(mp), SessionParams{});
  EXPECT_THROW(session.run(), ParseError);
  EXPECT_NE(session.wait().error.find("scan002.ply"), std::string::npos) << session.wait().error;
  EXPECT_LE(session.wait().scans, 2u);  // the stop drops what was still queued

  // A good run through a borrowed Mapper: the names of the mapped scans come back in order.
  Mapper m(mp);
  SourceOptions first_two;
  first_two.end = 1;
  MappingSession ok(open_scan_source(tmp.path(), first_two), borrow_mapper(m), SessionParams{});
  const SessionResult& r = ok.run();
  EXPECT_EQ(r.scans, 2u);
  ASSERT_EQ(r.names.size(), 2u);
  EXPECT_EQ(r.names[1], "scan001");
  EXPECT_EQ(m.num_scans(), 2u);
}
