// Runs the built `rescuemap register` and checks its output, report and exit codes.

#include <sys/wait.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "cli_test_util.hpp"
#include "common/test_data.hpp"
#include "rescuemap/core/rotation.hpp"
#include "rescuemap/core/transform.hpp"
#include "rescuemap/io/cloud_io.hpp"

namespace rescuemap {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

using testing::CliRun;
using testing::slurp;

// The shared scratch directory, with `/` giving strings: these tests build shell
// command lines by concatenation.
class RegTempDir {
 public:
  std::string operator/(const std::string& name) const { return (dir_ / name).string(); }
  const testing::CliTempDir& base() const { return dir_; }

 private:
  testing::CliTempDir dir_{"register_cli"};
};

CliRun run_register(const RegTempDir& dir, const std::string& args) {
  return testing::run_rescuemap(dir.base(), "register " + args);
}

// Floor, two walls and a box (m), randomly sampled.
PointCloud scene(std::uint64_t seed, int n) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<float> u(0.0f, 1.0f);
  PointCloud c;
  for (int i = 0; i < n; ++i) {
    const float a = 4.0f * u(rng), b = 3.0f * u(rng);
    switch (i % 4) {
      case 0: c.points.emplace_back(a, b, 0.0f); break;
      case 1: c.points.emplace_back(a, 0.0f, 0.8f * b); break;
      case 2: c.points.emplace_back(0.0f, b, 0.6f * a); break;
      default: c.points.emplace_back(1.5f + 0.5f * u(rng), 1.0f + 0.5f * u(rng), 0.5f); break;
    }
  }
  return c;
}

struct Fixture {
  RegTempDir dir;
  Transform T_true = make_transform(rotation_from_rpy(0.02, -0.03, 0.1), Eigen::Vector3d(0.15, -0.1, 0.05));
  Fixture() {
    write_cloud(dir / "target.xyz", scene(1, 6000));
    write_cloud(dir / "source.ply", transformed(scene(2, 4000), T_true.inverse()));
  }
  std::string clouds() const { return "'" + dir / "source.ply" + "' '" + dir / "target.xyz" + "'"; }
};

TEST(RegisterCommand, HelpNamesEveryFlagWithUnits) {
  RegTempDir dir;
  const CliRun r = run_register(dir, "--help");
  ASSERT_EQ(r.code, 0);
  for (const char* flag : {"--init", "--minimizer", "--max-dist", "--max-iter", "--epsilon", "--shrink", "--min-dist",
                           "--voxel", "--threads", "--backend", "--filter-range", "--output", "--report", "(m)"})
    EXPECT_NE(r.out.find(flag), std::string::npos) << flag;
}

TEST(RegisterCommand, SyntheticPairReportAndOutput) {
  Fixture f;
  for (const char* m : {"svd", "dualquat", "plane", "gicp"}) {
    const CliRun r = run_register(f.dir, f.clouds() + " --minimizer " + m +
                                          " --max-dist 0.5 --shrink 0.8 --min-dist 0.05 --max-iter 100 --epsilon 1e-12"
                                          " --threads 2 --trace --report '" + f.dir / "r.json" + "' --output '" +
                                          f.dir / "moved.pcd" + "'");
    ASSERT_EQ(r.code, 0) << m << "\n" << r.out << r.err;
    EXPECT_NE(r.out.find("T_target_source"), std::string::npos);
    const json j = json::parse(slurp(f.dir / "r.json"));
    ASSERT_EQ(j["T_target_source"].size(), 16u);
    Eigen::Matrix4d M;
    for (int i = 0; i < 16; ++i) M(i / 4, i % 4) = j["T_target_source"][i].get<double>();
    const Transform T(M);
    // Source and target are independent samplings (~9 cm spacing) of the same surfaces, so
    // point-to-point ICP keeps a small sampling bias; accuracy proper is tested in tests/icp.
    EXPECT_LT(rotation_angle(T.inverse() * f.T_true), 0.005) << m;
    EXPECT_LT((T.translation() - f.T_true.translation()).norm(), 0.005) << m;
    EXPECT_EQ(j["converged"], true);
    EXPECT_GT(j["iterations"].get<int>(), 1);
    EXPECT_LT(j["rmse"].get<double>(), 0.05);
    EXPECT_GT(j["inlier_ratio"].get<double>(), 0.7);  // within the final 5 cm at ~9 cm sampling
    EXPECT_GE(j["time_ms"].get<double>(), 0.0);
    EXPECT_EQ(j["trace"].size(), static_cast<std::size_t>(j["iterations"].get<int>()));
    const PointCloud moved = read_cloud(f.dir / "moved.pcd");
    EXPECT_EQ(moved.size(), 4000u);
  }
}

TEST(RegisterCommand, InitFileVoxelAndNotConverged) {
  Fixture f;
  // Start from the truth, given as x y z roll pitch yaw.
  const Eigen::Vector3d rpy = rpy_from_rotation(f.T_true.linear());
  std::ofstream(f.dir / "init.txt") << f.T_true.translation().transpose() << " " << rpy.transpose() << "\n";
  CliRun r = run_register(f.dir, f.clouds() + " --init '" + f.dir / "init.txt" + "' --max-dist 0.1 --voxel 0.05 --report '" +
                                  f.dir / "r.json" + "'");
  ASSERT_EQ(r.code, 0) << r.err;
  const json j = json::parse(slurp(f.dir / "r.json"));
  EXPECT_LT(j["source_points"].get<int>(), 4000);  // voxel-reduced
  // From the truth the default (relative) rules stop within a few dozen iterations (measured 24).
  EXPECT_LE(j["iterations"].get<int>(), 30);
  EXPECT_NE(j["stop"].get<std::string>(), "max-iterations");
  // One iteration with epsilon 0 cannot converge: exit 3.
  r = run_register(f.dir, f.clouds() + " --max-iter 1 --epsilon 0");
  EXPECT_EQ(r.code, 3) << r.err;
  EXPECT_NE(r.out.find("converged    no (max-iterations)"), std::string::npos);
}

TEST(RegisterCommand, BadInputExitsTwoWithMessage) {
  Fixture f;
  CliRun r = run_register(f.dir, "'" + f.dir / "missing.xyz" + "' '" + f.dir / "target.xyz" + "'");
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("missing.xyz"), std::string::npos) << r.err;
  r = run_register(f.dir, f.clouds() + " --minimizer lm");
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("svd, ortho, quat, dualquat, plane"), std::string::npos) << r.err;
  r = run_register(f.dir, f.clouds() + " --shrink 1.5");
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("shrink"), std::string::npos) << r.err;
  r = run_register(f.dir, f.clouds() + " --backend nosuch");
  EXPECT_EQ(r.code, 2);
  r = run_register(f.dir, f.clouds() + " --filter-range 5 1");
  EXPECT_EQ(r.code, 2);
  std::ofstream(f.dir / "bad.xyz") << "1 2 3\n4 five 6\n";
  r = run_register(f.dir, "'" + f.dir / "bad.xyz" + "' '" + f.dir / "target.xyz" + "'");
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("bad.xyz:2"), std::string::npos) << r.err;
  std::ofstream(f.dir / "bad_init.txt") << "1 2 3 4\n";
  r = run_register(f.dir, f.clouds() + " --init '" + f.dir / "bad_init.txt" + "'");
  EXPECT_EQ(r.code, 2) << r.err;
}

TEST(RegisterCommand, ThreeDtkPairWithPoseFiles) {
  REQUIRE_DATA("3dtk_dat/scan001.3d");
  RegTempDir dir;
  const std::string d = (rescuemap::testing::data_dir() / "3dtk_dat").string();
  const CliRun r = run_register(dir, "'" + d + "/scan001.3d' '" + d + "/scan000.3d' --init '" + d +
                                      "/scan001.pose' --init-target '" + d +
                                      "/scan000.pose' --filter-range 0.48 30 --voxel 0.05 --threads 2 --report '" +
                                      dir / "r.json" + "'");
  ASSERT_EQ(r.code, 0) << r.out << r.err;
  const json j = json::parse(slurp(dir / "r.json"));
  EXPECT_GT(j["inlier_ratio"].get<double>(), 0.7);
  EXPECT_LT(j["rmse"].get<double>(), 0.1);
}

}  // namespace
}  // namespace rescuemap
