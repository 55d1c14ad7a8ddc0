// The command line on hostile and real-world input (issue 15, docs/io.md): exit codes
// (2 bad input/usage, 1 I/O failure), FIFOs refused, trajectories to .pose/.frames,
// double coordinates through convert/info, a 1e30 point in a mapped directory,
// serve dumps played back by map, and a resume with other settings refused.

#include <gtest/gtest.h>

#include <sys/stat.h>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <cstring>
#include <random>
#include <sstream>
#include <string>

#include "cli_test_util.hpp"
#include "rescuemap/core/transform.hpp"
#include "rescuemap/io/cloud_io.hpp"
#include "rescuemap/io/dump.hpp"
#include "rescuemap/io/pose_io.hpp"
#include "rescuemap/io/trajectory_io.hpp"

using namespace rescuemap;
using rescuemap::testing::CliRun;
using rescuemap::testing::CliTempDir;
using rescuemap::testing::run_rescuemap;
using rescuemap::testing::write_text;

namespace {

std::string hq(const std::filesystem::path& p) { return "'" + p.string() + "'"; }

// A small scene the mapper can register: three walls and a floor, seen from near the origin.
PointCloud hroom(unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> u(-2.0f, 2.0f);
  PointCloud c;
  for (int i = 0; i < 600; ++i) {
    const float a = u(rng), b = u(rng);
    switch (i % 4) {
      case 0: c.points.emplace_back(a, b, -1.0f); break;
      case 1: c.points.emplace_back(3.0f, a, b); break;
      case 2: c.points.emplace_back(a, 3.0f, b); break;
      default: c.points.emplace_back(a, -3.0f, b + 0.5f * a); break;
    }
  }
  return c;
}

}  // namespace

TEST(HostileCli, FifoAndDeviceInputsExit2) {
  CliTempDir d;
  ASSERT_EQ(::mkfifo((d / "x.xyz").c_str(), 0600), 0);
  CliRun r = run_rescuemap(d, "info " + hq(d / "x.xyz"));
  EXPECT_EQ(r.code, 2) << r.err;
  EXPECT_NE(r.err.find("FIFO"), std::string::npos) << r.err;
  std::filesystem::create_symlink("/dev/zero", d / "z.xyz");
  r = run_rescuemap(d, "convert " + hq(d / "z.xyz") + " " + hq(d / "o.ply"));
  EXPECT_EQ(r.code, 2) << r.err;
  EXPECT_NE(r.err.find("character device"), std::string::npos) << r.err;
}

TEST(HostileCli, IoFailureExits1BadInputExits2) {
  CliTempDir d;
  write_text(d / "a.xyz", "1 2 3\n4 5 6\n");
  CliRun r = run_rescuemap(d, "convert " + hq(d / "a.xyz") + " " + hq(d / "no" / "such" / "dir" / "o.ply"));
  EXPECT_EQ(r.code, 1) << r.err;  // README: 1 = I/O failure
  EXPECT_NE(r.err.find("No such file or directory"), std::string::npos) << r.err;
  write_text(d / "bad.xyz", "1 2 3\n4 x 6\n");
  r = run_rescuemap(d, "convert " + hq(d / "bad.xyz") + " " + hq(d / "o.ply"));
  EXPECT_EQ(r.code, 2) << r.err;
  EXPECT_NE(r.err.find("bad.xyz:2"), std::string::npos) << r.err;
}

TEST(HostileCli, ConvertTumWritesRealPoseAndFrames) {
  CliTempDir d;
  write_text(d / "one.tum", "0 1.5 -2 0.25 0 0 0.38268343236508978 0.92387953251128674\n");
  CliRun r = run_rescuemap(d, "convert " + hq(d / "one.tum") + " " + hq(d / "out.pose"));
  ASSERT_EQ(r.code, 0) << r.err;
  const Transform T = read_pose(d / "out.pose");  // a real 3DTK .pose (cm, degrees), not TUM text
  EXPECT_NEAR(T.translation().x(), 1.5, 1e-9);
  EXPECT_NEAR(T.translation().y(), -2.0, 1e-9);
  EXPECT_NEAR(rotation_angle(T), std::numbers::pi / 4, 1e-9);
  const std::string pose_text = rescuemap::testing::slurp(d / "out.pose");
  EXPECT_EQ(std::count(pose_text.begin(), pose_text.end(), '\n'), 2) << pose_text;

  write_text(d / "three.tum", "0 0 0 0 0 0 0 1\n1 1 0 0 0 0 0 1\n2 2 0 0 0 0 0 1\n");
  r = run_rescuemap(d, "convert " + hq(d / "three.tum") + " " + hq(d / "out3.pose"));
  EXPECT_EQ(r.code, 2) << r.err;
  EXPECT_NE(r.err.find("holds one pose"), std::string::npos) << r.err;
  r = run_rescuemap(d, "convert " + hq(d / "three.tum") + " " + hq(d / "out.frames"));
  ASSERT_EQ(r.code, 0) << r.err;
  const auto frames = read_frames(d / "out.frames");
  ASSERT_EQ(frames.size(), 3u);
  EXPECT_NEAR(frames[2].T_ours.translation().x(), 2.0, 1e-9);
}

TEST(HostileCli, ConvertAndInfoKeepDoubleCoordinates) {
  CliTempDir d;
  write_text(d / "utm.xyz", "500123.456 5400321.123 312.5\n500124.789 5400322.001 313.125\n");
  CliRun r = run_rescuemap(d, "convert " + hq(d / "utm.xyz") + " " + hq(d / "utm.pcd"));
  ASSERT_EQ(r.code, 0) << r.err;
  r = run_rescuemap(d, "convert " + hq(d / "utm.pcd") + " " + hq(d / "back.xyz"));
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_EQ(rescuemap::testing::slurp(d / "back.xyz"), "500123.456 5400321.123 312.5\n500124.789 5400322.001 313.125\n");
  r = run_rescuemap(d, "info --json " + hq(d / "utm.pcd"));
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.out.find("\"storage\":\"double\""), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("\"shifted\":true"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("500123.456"), std::string::npos) << r.out;  // bbox from the doubles
}

TEST(HostileCli, ColumnsAndBinLayoutFlags) {
  CliTempDir d;
  write_text(d / "n.xyz", "1 2 3 0 0 1\n4 5 6 1 0 0\n7 8 9 0 1 0\n");
  CliRun r = run_rescuemap(d, "info --json --columns x,y,z,nx,ny,nz " + hq(d / "n.xyz"));
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.out.find("\"has_normals\":true"), std::string::npos) << r.out;
  EXPECT_TRUE(r.err.empty()) << r.err;  // no guess, no warning
  r = run_rescuemap(d, "info --json " + hq(d / "n.xyz"));
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.err.find("warning:"), std::string::npos) << r.err;
  r = run_rescuemap(d, "info --bin-layout x,y " + hq(d / "n.xyz"));
  EXPECT_EQ(r.code, 2) << r.err;
}

TEST(HostileCli, MapDropsAPointAt1e30AndNamesTheFile) {
  CliTempDir d;
  const auto dir = d / "scans";
  std::filesystem::create_directories(dir);
  for (int i = 0; i < 3; ++i) {
    PointCloud c = hroom(static_cast<unsigned>(i));
    if (i == 1) c.points[7] = Point3f(1e30f, 0.0f, 0.0f);
    write_cloud(dir / ("scan00" + std::to_string(i) + ".ply"), c);
  }
  const CliRun r = run_rescuemap(d, "map --quiet --trajectory " + hq(d / "t.tum") + " " + hq(dir));
  EXPECT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.err.find("scan001.ply"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("dropped"), std::string::npos) << r.err;
  EXPECT_EQ(read_trajectory(d / "t.tum").size(), 3u);
}

TEST(HostileCli, MapPlaysBackADumpWithAServeConfig) {
  CliTempDir d;
  // Both config records serve has written: the whole serve profile (before issue 15) and the
  // map profile plus a "recording" section (now).
  const std::string legacy =
      "profile: mapping3DDump\nsource:\n  type: simulation\n  pace: real\n  seed: 1\nmapper:\n  strategy: metascan\n"
      "  threads: 1\n  voxel: 0.05\nsinks:\n  publish: true\n  dump: rescuemap_dump\n  resume: true\n"
      "server:\n  listen: 127.0.0.1\n  port: 8080\n";
  const std::string now = "strategy: metascan\nvoxel:\n  size: 0.05\nrecording:\n  source: simulation\n  input: \"\"\n"
                          "  seed: 1\n";
  for (const auto& [name, config] : {std::pair<std::string, std::string>{"legacy", legacy}, {"now", now}}) {
    SCOPED_TRACE(name);
    const auto dir = d / name;
    {
      DumpWriter w(dir, config);
      for (int i = 0; i < 3; ++i) w.write_scan(DumpScan{i, static_cast<double>(i), Transform::Identity(), hroom(7)});
      w.close();
    }
    const CliRun r = run_rescuemap(d, "map --quiet " + hq(dir));
    EXPECT_EQ(r.code, 0) << r.err;
    const CliRun pc = run_rescuemap(d, "map --print-config " + hq(dir));
    EXPECT_NE(pc.out.find("size: 0.05"), std::string::npos) << pc.out;
  }
}

TEST(HostileCli, ServeDumpPlaysBackInMapAndAResumeWithOtherSettingsIsRefused) {
  CliTempDir d;
  const auto dump = d / "run";
  const std::string common = "serve --profile mapping3DDump --pace max --max-scans 2 --port 0 --exit-when-done "
                             "--dump " + hq(dump) + " --map-out " + hq(d / "map");
  CliRun r = run_rescuemap(d, common + " --seed 1");
  if (r.code != 0 && r.err.find("unknown") != std::string::npos && r.err.find("serve") != std::string::npos)
    GTEST_SKIP() << "built without the server";
  ASSERT_EQ(r.code, 0) << r.out << r.err;
  r = run_rescuemap(d, "map --quiet " + hq(dump));
  EXPECT_EQ(r.code, 0) << r.err;  // was: unknown key 'profile', exit 2
  r = run_rescuemap(d, common + " --seed 2");
  EXPECT_EQ(r.code, 2) << r.out << r.err;
  EXPECT_NE(r.err.find("other settings"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("seed"), std::string::npos) << r.err;
  // The same settings in other words (no comments, as records were written before issue 16)
  // are the same run: the resume goes on.
  std::string same;
  {
    std::istringstream in(read_dump(dump).config_yaml);
    for (std::string line; std::getline(in, line);) {
      if (line.empty() || line[0] == '#') continue;
      const auto hash = line.find(" #");
      same += (hash == std::string::npos ? line : line.substr(0, hash)) + "\n";
    }
  }
  const auto reworded = d / "reworded";
  {
    DumpWriter w(reworded, same);
    for (int i = 0; i < 2; ++i) w.write_scan(DumpScan{i, static_cast<double>(i), Transform::Identity(), hroom(7)});
    w.close();
  }
  const std::string again = "serve --profile mapping3DDump --pace max --max-scans 2 --port 0 --exit-when-done --dump " +
                            hq(reworded) + " --map-out " + hq(d / "map2") + " --seed ";
  r = run_rescuemap(d, again + "1");
  EXPECT_EQ(r.code, 0) << r.out << r.err;
  r = run_rescuemap(d, again + "2");
  EXPECT_EQ(r.code, 2) << r.out << r.err;
}

// Issue 15, item 3 in `map`: a georeferenced run (UTM coordinates as PCD doubles) is mapped
// in a run origin and written back in double. Its poses must be the same run's poses in
// local coordinates, conjugated by the offset, and the map's points the local map's + offset.
TEST(HostileCli, MapKeepsGeoreferencedDoublesThroughARunOrigin) {
  CliTempDir d;
  const Eigen::Vector3d utm(552345.0, 5804321.0, 61.0);
  Transform motion = Transform::Identity();  // scan001 seen from a scanner 3 cm and 0.5 deg on
  motion.linear() = Eigen::AngleAxisd(0.5 * M_PI / 180.0, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  motion.translation() = Eigen::Vector3d(0.03, -0.01, 0.0);
  const PointCloud room = hroom(5);
  std::filesystem::create_directories(d / "local");
  std::filesystem::create_directories(d / "utm");
  for (int k = 0; k < 2; ++k) {
    const Transform T_scan_room = k == 0 ? Transform::Identity() : motion.inverse();
    PointCloud local;
    PreciseCloud geo;
    for (const Point3f& p : room.points) {
      const Eigen::Vector3d q = T_scan_room * p.cast<double>();
      local.points.push_back(q.cast<float>());
      geo.xyz.push_back(utm + q.cast<float>().cast<double>());  // the same float scan, offset exactly
    }
    geo.cloud.points.resize(geo.xyz.size(), Point3f::Zero());
    const std::string name = k == 0 ? "scan000.pcd" : "scan001.pcd";
    write_cloud(d / "local" / name, local);
    write_cloud(d / "utm" / name, geo);
  }
  const std::string flags = " --quiet --strategy pairwise --no-loop --max-dist 0.2 --max-iter 100";
  CliRun r = run_rescuemap(d, "map " + hq(d / "local") + flags + " --trajectory " + hq(d / "l.tum") + " --map " +
                                  hq(d / "l.pcd"));
  ASSERT_EQ(r.code, 0) << r.err;
  r = run_rescuemap(d, "map " + hq(d / "utm") + flags + " --trajectory " + hq(d / "g.tum") + " --map " +
                           hq(d / "g.pcd") + " --report " + hq(d / "g.json"));
  ASSERT_EQ(r.code, 0) << r.err;
  const Trajectory l = read_trajectory(d / "l.tum"), g = read_trajectory(d / "g.tum");
  ASSERT_EQ(l.size(), 2u);
  ASSERT_EQ(g.size(), 2u);
  // The local run found the motion (else the comparison below would prove little).
  EXPECT_LT((l.poses[1].translation() - motion.translation()).norm(), 2e-3);
  for (std::size_t k = 0; k < 2; ++k) {
    Transform want = l.poses[k];  // Tr(U) T Tr(-U)
    want.translation() = l.poses[k].translation() - l.poses[k].linear() * utm + utm;
    // Two ICP runs on float data 0.5 m apart agree to ICP's own accuracy (mm), not bit for bit;
    // a float-rounded UTM run would be off by decimetres (float spacing 0.5 m at 5.8e6 m).
    EXPECT_LT((g.poses[k].linear() - want.linear()).cwiseAbs().maxCoeff(), 1e-5) << k;
    EXPECT_LT((g.poses[k].translation() - want.translation()).norm(), 5e-3) << k;
  }
  // And the georeferenced run found the motion itself: its pose in the files' frame, taken
  // back by the offset, Tr(-U) T Tr(U), is the motion. Compared there, not in the files'
  // frame, where the rotation's float-level error (ICP on float points ends ~1e-9 rad off
  // in roll and pitch: GICP 2.7e-9 here) times the 5.8e6 m lever arm moves the translation
  // by up to 16 mm; that lever cancels in the comparison with the local run above, whose
  // rotation carries the same error.
  Transform back = g.poses[1];
  back.translation() = g.poses[1].translation() + g.poses[1].linear() * utm - utm;
  EXPECT_LT((back.linear() - motion.linear()).cwiseAbs().maxCoeff(), 1e-5);
  EXPECT_LT((back.translation() - motion.translation()).norm(), 5e-3);
  // The map in double, near the UTM coordinates, point by point the local map + offset.
  const PreciseCloud lm = read_cloud_precise(d / "l.pcd"), gm = read_cloud_precise(d / "g.pcd");
  ASSERT_EQ(gm.cloud.size(), lm.cloud.size());
  ASSERT_FALSE(gm.origin.isZero());
  double worst = 0.0;
  for (std::size_t i = 0; i < gm.cloud.size(); ++i) {
    const Eigen::Vector3d pg = gm.xyz.empty() ? gm.origin + gm.cloud.points[i].cast<double>() : gm.xyz[i];
    worst = std::max(worst, (pg - (lm.cloud.points[i].cast<double>() + utm)).norm());
  }
  EXPECT_LT(worst, 5e-3);
  EXPECT_NE(rescuemap::testing::slurp(d / "g.json").find("\"origin\""), std::string::npos);
}

// Issue 15, item 10: `serve` exits like every subcommand by the failure's kind: a bad scan
// in the middle of a directory is bad input (2, naming the file), not a generic 1.
TEST(HostileCli, ServeExitsTwoForABadScanMidRun) {
  CliTempDir d;
  std::filesystem::create_directories(d / "scans");
  write_cloud(d / "scans" / "scan000.ply", hroom(1));
  write_text(d / "scans" / "scan001.ply", "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nend_header\n1\n");
  const CliRun r = run_rescuemap(d, "serve --input " + hq(d / "scans") + " --pace max --port 0 --exit-when-done");
  if (r.code != 2 && r.err.find("without Boost") != std::string::npos) GTEST_SKIP() << "built without the server";
  EXPECT_EQ(r.code, 2) << r.out << r.err;
  EXPECT_NE(r.err.find("scan001.ply"), std::string::npos) << r.err;
}
