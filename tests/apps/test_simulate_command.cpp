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

#include "rescuemap/io/raw_log.hpp"
#include "rescuemap/io/trajectory_io.hpp"

namespace rescuemap {
namespace {

namespace fs = std::filesystem;

class SimTempDir {
 public:
  SimTempDir() {
    std::random_device rd;
    path_ = fs::temp_directory_path() / ("rescuemap_sim_cli_" + std::to_string(rd()) + std::to_string(rd()));
    fs::create_directories(path_);
  }
  ~SimTempDir() {
    std::error_code ec;
    fs::remove_all(path_, ec);
  }
  SimTempDir(const SimTempDir&) = delete;
  SimTempDir& operator=(const SimTempDir&) = delete;
  fs::path operator/(const std::string& name) const { return path_ / name; }

 private:
  fs::path path_;
};

std::string read_all(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

struct CliResult {
  int code = -1;
  std::string out, err;
};

CliResult rescuemap_cli(const SimTempDir& dir, const std::string& args) {
  const fs::path out = dir / "stdout.txt", err = dir / "stderr.txt";
  const std::string cmd =
      std::string("'") + RESCUEMAP_EXE + "' " + args + " >'" + out.string() + "' 2>'" + err.string() + "'";
  const int status = std::system(cmd.c_str());
  CliResult r;
  r.code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  r.out = read_all(out);
  r.err = read_all(err);
  return r;
}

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
    EXPECT_EQ(read_all(e.path()), read_all(dir / "b" / rel)) << rel;
  }
  // 3 × (.3d, .pose, .frames) + truth.tum, odometry.tum, raw.rmlog, simulation.yaml
  EXPECT_EQ(files, 13u);
  EXPECT_NE(read_all(dir / "a" / "scan001.3d"), read_all(dir / "c" / "scan001.3d"));
  EXPECT_NE(read_all(dir / "a" / "raw.rmlog"), read_all(dir / "c" / "raw.rmlog"));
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

TEST(SimulateCommand, ShippedDefaultProfileIsTheDefaults) {
  SimTempDir dir;
  const CliResult r = rescuemap_cli(dir, "simulate --print-profile");
  ASSERT_EQ(r.code, 0);
  EXPECT_EQ(r.out, read_all(fs::path(RESCUEMAP_SOURCE_DIR) / "profiles" / "sim-default.yaml"));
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
  const auto j = nlohmann::json::parse(read_all(dir / "r.json"));
  ASSERT_TRUE(j.contains("time_s"));
  for (const char* s : {"odometry", "metascan"}) {
    ASSERT_TRUE(j["strategies"].contains(s)) << s;
    EXPECT_GE(j["strategies"][s]["ate_rmse_m"].get<double>(), 0.0);
    EXPECT_GE(j["strategies"][s]["rot_rmse_deg"].get<double>(), 0.0);
  }
  EXPECT_NE(r.out.find("metascan"), std::string::npos);
  EXPECT_EQ(rescuemap_cli(dir, "demo --strategies nonsense --stops 3").code, 2);
}

}  // namespace rescuemap
