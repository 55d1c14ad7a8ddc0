// Runs the built `rescuemap simulate` and `rescuemap demo`: byte-identical
// datasets for a seed, profile errors with line numbers, the demo report.

#include <sys/wait.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>
#include <string>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "cli_test_util.hpp"
#include "rescuemap/io/raw_log.hpp"
#include "rescuemap/io/trajectory_io.hpp"

namespace rescuemap {
namespace {

namespace fs = std::filesystem;

using SimTempDir = testing::CliTempDir;
using CliResult = testing::CliRun;
using testing::slurp;

CliResult rescuemap_cli(const SimTempDir& dir, const std::string& args) { return testing::run_rescuemap(dir, args); }

// A coarse scanner keeps the test fast (also under sanitizers).
void write_small_profile(const fs::path& p) {
  std::ofstream(p) << "scanner:\n  step_deg: 1.0\n  scan_rate_hz: 10\ntilt:\n  sweep_time_s: 6\n";
}

}  // namespace

TEST(SimulateCommand, SameSeedGivesByteIdenticalFiles) {
  SimTempDir dir;
  write_small_profile(dir / "small.yaml");
  const std::string common = " --stops 3 --profile '" + (dir / "small.yaml").string() + "'";
  ASSERT_EQ(rescuemap_cli(dir, "simulate --out '" + (dir / "a").string() + "' --seed 7" + common).code, 0);
  ASSERT_EQ(rescuemap_cli(dir, "simulate --threads 1 --out '" + (dir / "b").string() + "' --seed 7" + common).code, 0);
  ASSERT_EQ(rescuemap_cli(dir, "simulate --out '" + (dir / "c").string() + "' --seed 8" + common).code, 0);
  std::size_t files = 0;
  for (const auto& e : fs::recursive_directory_iterator(dir / "a")) {
    if (!e.is_regular_file()) continue;
    const fs::path rel = fs::relative(e.path(), dir / "a");
    ++files;
    if (rel == "simulation.yaml") continue;  // records the thread count, which differs on purpose
    ASSERT_TRUE(fs::exists(dir / "b" / rel)) << rel;
    EXPECT_EQ(slurp(e.path()), slurp(dir / "b" / rel)) << rel;
  }
  // 3 × (.3d, .pose, .frames) + truth.tum, odometry.tum, raw.rmlog, simulation.yaml
  EXPECT_EQ(files, 13u);
  EXPECT_NE(slurp(dir / "a" / "scan001.3d"), slurp(dir / "c" / "scan001.3d"));
  EXPECT_NE(slurp(dir / "a" / "raw.rmlog"), slurp(dir / "c" / "raw.rmlog"));
  // The raw log holds the same stops, and its assembly matches the written scan sizes.
  const auto stops = read_raw_log_assembled(dir / "a" / "raw.rmlog");
  ASSERT_EQ(stops.size(), 3u);
  EXPECT_GT(stops[0].cloud.size(), 1000u);
  const Trajectory truth = read_trajectory(dir / "a" / "truth.tum");
  EXPECT_EQ(truth.size(), 3u);
}

TEST(SimulateCommand, ProfileErrorsNameTheLine) {
  SimTempDir dir;
  std::ofstream(dir / "bad.yaml") << "scanner:\n  range_max: 5.6\n  rnage_min: 0.1\n";
  const CliResult r = rescuemap_cli(dir, "simulate --out '" + (dir / "o").string() + "' --profile '" +
                                       (dir / "bad.yaml").string() + "'");
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("bad.yaml:3"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("scanner.rnage_min"), std::string::npos) << r.err;
  std::ofstream(dir / "range.yaml") << "tilt:\n  sweep_time_s: -1\n";
  const CliResult q = rescuemap_cli(dir, "simulate --out '" + (dir / "o").string() + "' --profile '" +
                                       (dir / "range.yaml").string() + "'");
  EXPECT_EQ(q.code, 2);
  EXPECT_NE(q.err.find("tilt.sweep_time_s"), std::string::npos) << q.err;
}

// --threads and --set are bound to the simulator's schema: parsed and range-checked
// there (the range spelled once, also for a profile's line), applied over --profile.
TEST(SimulateCommand, FlagsAreTheSchemasKeys) {
  SimTempDir dir;
  std::ofstream(dir / "p.yaml") << "threads: 3\npath:\n  loops: 2\n";
  const CliResult r = rescuemap_cli(dir, "simulate --print-profile --profile '" + (dir / "p.yaml").string() +
                                       "' --set path.laps=4 --set arena.fiducials=5");
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.out.find("threads: 3 "), std::string::npos);
  EXPECT_NE(r.out.find("  loops: 2.0 "), std::string::npos);
  EXPECT_NE(r.out.find("  laps: 4 "), std::string::npos);
  EXPECT_NE(r.out.find("  fiducials: 5 "), std::string::npos);
  const CliResult over = rescuemap_cli(dir, "simulate --print-profile --threads 1 --profile '" +
                                            (dir / "p.yaml").string() + "'");
  EXPECT_NE(over.out.find("threads: 1 "), std::string::npos) << over.out;  // the flag over the profile
  const CliResult bad = rescuemap_cli(dir, "simulate --print-profile --set path.loops=50");
  EXPECT_EQ(bad.code, 2);
  EXPECT_NE(bad.err.find("path.loops = 50 is out of range [0, 20]"), std::string::npos) << bad.err;
  const CliResult threads = rescuemap_cli(dir, "simulate --print-profile --threads 0");
  EXPECT_EQ(threads.code, 2);
  EXPECT_NE(threads.err.find("threads = 0 is out of range [1, 256]"), std::string::npos) << threads.err;
  std::ofstream(dir / "arena.yaml") << "arena:\n  path_width: 0.1\n";
  const CliResult line = rescuemap_cli(dir, "simulate --print-profile --profile '" + (dir / "arena.yaml").string() + "'");
  EXPECT_EQ(line.code, 2);
  EXPECT_NE(line.err.find("arena.yaml:2"), std::string::npos) << line.err;
  EXPECT_NE(line.err.find("arena.path_width = 0.1 is out of range [0.6, 5] (m)"), std::string::npos) << line.err;
  const CliResult help = rescuemap_cli(dir, "simulate --help");
  EXPECT_NE(help.out.find("threads: threads for the ray casting ([1, 256], default 2)"), std::string::npos) << help.out;
}

TEST(SimulateCommand, ShippedDefaultProfileIsTheDefaults) {
  SimTempDir dir;
  const CliResult r = rescuemap_cli(dir, "simulate --print-profile");
  ASSERT_EQ(r.code, 0);
  EXPECT_EQ(r.out, slurp(fs::path(RESCUEMAP_SOURCE_DIR) / "profiles" / "sim-default.yaml"));
  const CliResult again = rescuemap_cli(dir, "simulate --print-profile --profile '" +
                                           (fs::path(RESCUEMAP_SOURCE_DIR) / "profiles" / "sim-default.yaml").string() +
                                           "'");
  EXPECT_EQ(again.out, r.out);
}

TEST(DemoCommand, ReportHasStrategiesWithErrors) {
  SimTempDir dir;
  write_small_profile(dir / "small.yaml");
  const CliResult r = rescuemap_cli(dir, "demo --stops 4 --no-maps --strategies odometry,metascan --out '" +
                                       (dir / "demo").string() + "' --report '" + (dir / "r.json").string() +
                                       "' --profile '" + (dir / "small.yaml").string() + "'");
  ASSERT_EQ(r.code, 0) << r.err;
  const auto j = nlohmann::json::parse(slurp(dir / "r.json"));
  ASSERT_TRUE(j.contains("time_s"));
  for (const char* s : {"odometry", "metascan"}) ASSERT_TRUE(j["strategies"].contains(s)) << s;
  // The main job's claim: metascan removes most of the odometry's error. Measured
  // here (seed 1): ATE 2.3 cm against 10.9 cm, rotation 2.4° against 85° (seeds
  // 2 and 3: 1.0 / 8.8 cm and 1.3 / 8.4 cm).
  const auto& odo = j["strategies"]["odometry"];
  const auto& meta = j["strategies"]["metascan"];
  EXPECT_GT(odo["ate_rmse_m"].get<double>(), 0.05);  // the odometry really is off
  EXPECT_LT(meta["ate_rmse_m"].get<double>(), 0.5 * odo["ate_rmse_m"].get<double>());
  EXPECT_LT(meta["rot_rmse_deg"].get<double>(), 0.5 * odo["rot_rmse_deg"].get<double>());
  EXPECT_NE(r.out.find("metascan"), std::string::npos);
  EXPECT_EQ(rescuemap_cli(dir, "demo --strategies nonsense --stops 3").code, 2);
}

}  // namespace rescuemap
