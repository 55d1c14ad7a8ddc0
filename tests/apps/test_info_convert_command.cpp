// Runs the built `rescuemap info` and `rescuemap convert` and checks their
// outputs, files and exit codes (the --json contract and 0/2).

#include <sys/wait.h>

#include <cstdio>
#include <filesystem>
#include <random>
#include <string>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "cli_test_util.hpp"
#include "common/test_data.hpp"
#include "rescuemap/io/cloud_io.hpp"
#include "rescuemap/io/trajectory_io.hpp"

namespace rescuemap {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

using Tmp = testing::CliTempDir;

testing::CliRun run_cli(const std::string& args, const Tmp& tmp) { return testing::run_rescuemap(tmp, args); }

void write(const fs::path& p, const std::string& s) { testing::write_text(p, s); }

TEST(InfoCommand, JsonContractOnSmallFile) {
  Tmp t;
  write(t / "a.xyz", "1 0 0\n0 2 0\n0 0 -3\n0 0 0\n");
  const testing::CliRun r = run_cli("info " + (t / "a.xyz").string() + " --json --drop-zero", t);
  ASSERT_EQ(r.code, 0) << r.err;
  const json j = json::parse(r.out);
  EXPECT_EQ(j["format"], "xyz");
  EXPECT_EQ(j["points"], 3);
  EXPECT_EQ(j["read"], 4);
  EXPECT_EQ(j["dropped"], 1);
  EXPECT_EQ(j["dropped_by"]["zero"], 1);
  EXPECT_EQ(j["bbox_min"], json::array({0.0, 0.0, -3.0}));
  EXPECT_EQ(j["bbox_max"], json::array({1.0, 2.0, 0.0}));
  EXPECT_DOUBLE_EQ(j["range"]["min"].get<double>(), 1.0);
  EXPECT_DOUBLE_EQ(j["range"]["median"].get<double>(), 2.0);
  EXPECT_DOUBLE_EQ(j["range"]["max"].get<double>(), 3.0);
}

TEST(InfoCommand, RealScanWithRangeFilterAndTextOutput) {
  REQUIRE_DATA("3dtk_dat/scan000.3d");
  Tmp t;
  const std::string scan = (rescuemap::testing::data_dir() / "3dtk_dat/scan000.3d").string();
  const testing::CliRun r = run_cli("info " + scan + " --json --min-range 0.48 --max-range 30", t);
  ASSERT_EQ(r.code, 0) << r.err;
  const json j = json::parse(r.out);
  EXPECT_EQ(j["format"], "uos");
  EXPECT_EQ(j["read"], 81360);
  EXPECT_EQ(j["points"].get<int>() + j["dropped"].get<int>(), 81360);
  EXPECT_GT(j["dropped"].get<int>(), 0);
  EXPECT_LE(j["range"]["max"].get<double>(), 30.0);
  EXPECT_GE(j["range"]["min"].get<double>(), 0.48 - 1e-6);
  const testing::CliRun text = run_cli("info " + scan, t);
  ASSERT_EQ(text.code, 0);
  EXPECT_NE(text.out.find("81360 (read 81360"), std::string::npos) << text.out;
}

TEST(InfoCommand, DirectoryListsScansAndPoses) {
  REQUIRE_DATA("3dtk_dat/scan002.pose");
  Tmp t;
  const testing::CliRun r = run_cli("info " + (rescuemap::testing::data_dir() / "3dtk_dat").string() + " --json", t);
  ASSERT_EQ(r.code, 0) << r.err;
  const json j = json::parse(r.out);
  EXPECT_EQ(j["format"], "directory");
  ASSERT_EQ(j["scans"].size(), 3u);
  EXPECT_EQ(j["points"], 3 * 81360);
  EXPECT_EQ(j["scans"][1]["pose_file"], "scan001.pose");
  EXPECT_NEAR(j["scans"][1]["position"][0].get<double>(), 1.57, 0.05);
}

// info lists a directory by the pipeline's rule (the scans and poses a mapper reads):
// numbered clouds placed by a TUM trajectory given with --poses.
TEST(InfoCommand, DirectoryWithATrajectory) {
  Tmp t;
  const fs::path dir = t / "scans";
  fs::create_directories(dir);
  Trajectory traj;
  for (int k = 0; k < 2; ++k) {
    PointCloud c;
    for (int i = 0; i < 4; ++i) c.points.emplace_back(1.0f + static_cast<float>(i), 0.0f, 0.0f);
    write_cloud(dir / (k == 0 ? "scan000.ply" : "scan001.ply"), c);
    Transform T = Transform::Identity();
    T.translation() = Eigen::Vector3d(10.0 * k, 0.0, 0.0);
    traj.stamps.push_back(k);
    traj.poses.push_back(T);
  }
  write_tum(t / "poses.tum", traj);
  const testing::CliRun r = run_cli("info '" + dir.string() + "' --json --poses '" + (t / "poses.tum").string() + "'", t);
  ASSERT_EQ(r.code, 0) << r.err;
  const json j = json::parse(r.out);
  ASSERT_EQ(j["scans"].size(), 2u);
  EXPECT_EQ(j["scans"][1]["pose_file"], "poses.tum");
  EXPECT_NEAR(j["scans"][1]["position"][0].get<double>(), 10.0, 1e-6);
  EXPECT_NEAR(j["bbox_max"][0].get<double>(), 14.0, 1e-5);  // scan001 placed by its pose
  const testing::CliRun plain = run_cli("info '" + dir.string() + "' --json", t);
  ASSERT_EQ(plain.code, 0) << plain.err;
  EXPECT_TRUE(json::parse(plain.out)["scans"][1]["pose_file"].is_null());
}

TEST(InfoCommand, BadInputExitsTwoWithFileAndLine) {
  Tmp t;
  write(t / "bad.3d", "1 2 3\n4 five 6\n");
  const testing::CliRun r = run_cli("info " + (t / "bad.3d").string(), t);
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("bad.3d:2"), std::string::npos) << r.err;
  EXPECT_EQ(run_cli("info " + (t / "missing.ply").string(), t).code, 2);
  EXPECT_EQ(run_cli("info " + (t / "bad.3d").string() + " --min-range -1", t).code, 2);
  fs::create_directories(t / "empty_dir");
  const testing::CliRun e = run_cli("info " + (t / "empty_dir").string(), t);
  EXPECT_EQ(e.code, 2);
  EXPECT_NE(e.err.find("no numbered scans"), std::string::npos) << e.err;
  EXPECT_EQ(run_cli("info", t).code, 2);
}

TEST(InfoCommand, HelpExplainsFlags) {
  Tmp t;
  const testing::CliRun r = run_cli("info --help", t);
  EXPECT_EQ(r.code, 0);
  for (const char* flag : {"--json", "--min-range", "--max-range", "--drop-zero", "--raw", "metres"})
    EXPECT_NE(r.out.find(flag), std::string::npos) << flag;
}

TEST(ConvertCommand, CloudToEveryFormatAndBack) {
  Tmp t;
  write(t / "in.xyz", "1.5 -2 3 0.25\n0.1 0.2 0.3 1\n40 0 0 2\n");
  for (const char* out : {"o.ply", "o.pcd", "o.bin", "o.xyz", "o.3d"}) {
    const testing::CliRun r = run_cli("convert " + (t / "in.xyz").string() + " " + (t / out).string(), t);
    ASSERT_EQ(r.code, 0) << out << r.err;
    const PointCloud c = read_cloud(t / out);
    ASSERT_EQ(c.size(), 3u) << out;
    EXPECT_NEAR(c.points[0].x(), 1.5f, 1e-5) << out;
    EXPECT_NEAR(c.points[0].y(), -2.0f, 1e-5) << out;
  }
  // The .3d file itself is in 3DTK centimetres: x3 = -100 y.
  ReadOptions raw;
  raw.convert_3dtk_frame = false;
  EXPECT_NEAR(read_cloud(t / "o.3d", raw).points[0].x(), 200.0f, 1e-3);
}

TEST(ConvertCommand, FilterRangeAndEncodingsAndFrom3dtk) {
  Tmp t;
  write(t / "in.xyz", "1.5 -2 3\n0.1 0.2 0.3\n40 0 0\n");
  testing::CliRun r = run_cli("convert " + (t / "in.xyz").string() + " " + (t / "f.pcd").string() +
                  " --filter-range 1 10 --encoding compressed",
              t);
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.out.find("dropped 2"), std::string::npos) << r.out;
  EXPECT_EQ(read_cloud(t / "f.pcd").size(), 1u);
  r = run_cli("convert " + (t / "in.xyz").string() + " " + (t / "be.ply").string() + " --encoding binary_be", t);
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_EQ(read_cloud(t / "be.ply").size(), 3u);
  // --from-3dtk-frame: the xyz numbers are 3DTK centimetres: (1.5, -2, 3) -> (0.03, -0.015, -0.02) m.
  r = run_cli("convert " + (t / "in.xyz").string() + " " + (t / "m.ply").string() + " --from-3dtk-frame", t);
  ASSERT_EQ(r.code, 0) << r.err;
  const PointCloud m = read_cloud(t / "m.ply");
  EXPECT_NEAR(m.points[0].x(), 0.03f, 1e-7);
  EXPECT_NEAR(m.points[0].y(), -0.015f, 1e-7);
  EXPECT_NEAR(m.points[0].z(), -0.02f, 1e-7);
  // Refusals: big-endian PCD, compressed PLY, unknown extension, bad range, missing input.
  EXPECT_EQ(run_cli("convert " + (t / "in.xyz").string() + " " + (t / "x.pcd").string() + " --encoding binary_be", t).code, 2);
  EXPECT_EQ(run_cli("convert " + (t / "in.xyz").string() + " " + (t / "x.ply").string() + " --encoding compressed", t).code, 2);
  EXPECT_EQ(run_cli("convert " + (t / "in.xyz").string() + " " + (t / "x.las").string(), t).code, 2);
  EXPECT_EQ(run_cli("convert " + (t / "in.xyz").string() + " " + (t / "x.ply").string() + " --filter-range 5 1", t).code, 2);
  EXPECT_EQ(run_cli("convert " + (t / "nope.xyz").string() + " " + (t / "x.ply").string(), t).code, 2);
  // A directory that does not exist is the file system failing, not bad input: exit 1 (README).
  EXPECT_EQ(run_cli("convert " + (t / "in.xyz").string() + " " + (t / "no_dir" / "x.ply").string(), t).code, 1);
  EXPECT_FALSE(fs::exists(t / "x.pcd"));
  EXPECT_FALSE(fs::exists(t / "x.ply"));
}

TEST(ConvertCommand, Trajectories) {
  REQUIRE_DATA("stanford_bunny/bun.conf");
  Tmp t;
  const std::string conf = (rescuemap::testing::data_dir() / "stanford_bunny/bun.conf").string();
  testing::CliRun r = run_cli("convert " + conf + " " + (t / "bunny.tum").string(), t);
  ASSERT_EQ(r.code, 0) << r.err;
  r = run_cli("convert " + (t / "bunny.tum").string() + " " + (t / "bunny.kitti").string(), t);
  ASSERT_EQ(r.code, 0) << r.err;
  const Trajectory a = read_trajectory(conf), b = read_trajectory(t / "bunny.kitti");
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t i = 0; i < a.size(); ++i)
    for (int k = 0; k < 16; ++k) EXPECT_NEAR(a.poses[i].matrix()(k / 4, k % 4), b.poses[i].matrix()(k / 4, k % 4), 1e-12);
  // A .txt TUM file is recognised as a trajectory.
  fs::copy_file(t / "bunny.tum", t / "traj.txt");
  r = run_cli("convert " + (t / "traj.txt").string() + " " + (t / "again.kitti").string(), t);
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_EQ(read_trajectory(t / "again.kitti").size(), 10u);
}

TEST(ConvertCommand, HelpExplainsFlags) {
  Tmp t;
  const testing::CliRun r = run_cli("convert --help", t);
  EXPECT_EQ(r.code, 0);
  for (const char* flag : {"--from-3dtk-frame", "--filter-range", "--encoding", "--raw", "--kind", "metres"})
    EXPECT_NE(r.out.find(flag), std::string::npos) << flag;
}

}  // namespace
}  // namespace rescuemap
