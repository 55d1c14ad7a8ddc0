// `rescuemap map` end to end: outputs, --print-config, out-of-range refusal,
// and dump playback (bit-identical poses; a dump cut short still plays).

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <sys/wait.h>
#include <unistd.h>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "common/test_data.hpp"

namespace {

namespace fs = std::filesystem;

int run(const std::string& args, std::string* out = nullptr) {
  const std::string cmd = std::string(RESCUEMAP_EXE) + " " + args + " 2>&1";
  FILE* p = ::popen(cmd.c_str(), "r");
  std::string text;
  char buf[4096];
  while (std::fgets(buf, sizeof buf, p)) text += buf;
  const int status = ::pclose(p);
  if (out) *out = text;
  return WEXITSTATUS(status);
}

std::string slurp(const fs::path& p) {
  std::ifstream in(p);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

fs::path temp_dir(const std::string& name) {
  const fs::path d = fs::temp_directory_path() / ("rescuemap_test_map_" + std::to_string(::getpid()) + "_" + name);
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

const std::string kFast = " --voxel 0.3 --sparse 0.2 --max-dist 1.0 --shrink 0.9 --min-dist 0.2 --max-iter 30 ";

TEST(MapCommand, PrintConfigAndOutOfRange) {
  std::string out;
  EXPECT_EQ(run("map --print-config --strategy pairwise --voxel 0.1", &out), 0);
  EXPECT_NE(out.find("strategy: pairwise"), std::string::npos) << out;
  EXPECT_NE(out.find("size: 0.1"), std::string::npos) << out;
  EXPECT_EQ(run("map --print-config --min-inlier-ratio 1.5", &out), 2);
  EXPECT_NE(out.find("rejection.min_inlier_ratio = 1.5 is out of range [0, 1]"), std::string::npos) << out;
  EXPECT_EQ(run("map --print-config --strategy loopy", &out), 2);
  const fs::path d = temp_dir("profile");
  std::ofstream(d / "bad.yaml") << "icp:\n  max_dist: 0.3\n  max_dsit: 2\n";
  EXPECT_EQ(run("map --print-config --profile " + (d / "bad.yaml").string(), &out), 2);
  EXPECT_NE(out.find("bad.yaml:3"), std::string::npos) << out;
  EXPECT_NE(out.find("unknown key 'icp.max_dsit'"), std::string::npos) << out;
  fs::remove_all(d);
}

TEST(MapCommand, RelaxFlagsAndMetascanBackend) {
  std::string out;
  EXPECT_EQ(run("map --print-config --link-dist 7.5 --no-loop --metascan-backend kdtree", &out), 0);
  EXPECT_NE(out.find("link_dist: 7.5"), std::string::npos) << out;
  EXPECT_NE(out.find("metascan_backend: kdtree"), std::string::npos) << out;
  const auto relax = out.find("relax:");
  ASSERT_NE(relax, std::string::npos) << out;
  EXPECT_NE(out.find("enabled: false", relax), std::string::npos) << out;  // the relaxation is off by default
  const auto loop = out.find("loop:");
  ASSERT_NE(loop, std::string::npos) << out;
  EXPECT_NE(out.find("enabled: false", loop), std::string::npos) << out;  // --no-loop
  EXPECT_EQ(run("map --print-config --relax", &out), 0);
  EXPECT_NE(out.find("enabled: true", out.find("relax:")), std::string::npos) << out;
  EXPECT_EQ(run("map --print-config --link-dist -1", &out), 2);
  EXPECT_NE(out.find("relax.link_dist = -1 is out of range"), std::string::npos) << out;
}

// Every profile key is reachable from the command line (--set), flags keep their names and
// help shows the key, unit, range and the default from the struct.
TEST(MapCommand, SchemaFlags) {
  std::string out;
  EXPECT_EQ(run("map --print-config --set icp.kernel=huber --set loop.scan_context_rings=30 --max-jump 2 30 "
                "--filter-range 0.5 20",
                &out),
            0)
      << out;
  EXPECT_NE(out.find("kernel: huber"), std::string::npos) << out;
  EXPECT_NE(out.find("scan_context_rings: 30"), std::string::npos) << out;
  EXPECT_NE(out.find("max_jump_translation: 2.0"), std::string::npos) << out;
  EXPECT_NE(out.find("max_jump_rotation_deg: 30.0"), std::string::npos) << out;
  EXPECT_NE(out.find("min_range: 0.5"), std::string::npos) << out;
  EXPECT_NE(out.find("max_range: 20.0"), std::string::npos) << out;
  EXPECT_EQ(run("map --print-config --set icp.nope=1", &out), 2);
  EXPECT_NE(out.find("unknown key 'icp.nope'"), std::string::npos) << out;
  EXPECT_EQ(run("map --print-config --set loop.min_gap=0", &out), 2);
  EXPECT_NE(out.find("loop.min_gap = 0 is out of range [1, 1e6]"), std::string::npos) << out;
  EXPECT_EQ(run("map --print-config --max-iter many", &out), 2);
  EXPECT_NE(out.find("needs an integer"), std::string::npos) << out;
  EXPECT_EQ(run("map --help", &out), 0);
  EXPECT_NE(out.find("icp.max_dist: correspondence distance of the first iteration (thesis fMaxDist); 0 = adaptive "
                     "(mapper: section adaptive) (m, [0, 1e6], default 0.0)"),
            std::string::npos)
      << out;
}

TEST(MapCommand, HannoverSubsetOutputsAndDumpPlaybackIsBitIdentical) {
  REQUIRE_DATA("hannover1_scans000-065/scan012.asc");
  const fs::path d = temp_dir("playback");
  const std::string input = (rescuemap::testing::data_dir() / "hannover1_scans000-065").string();
  std::string out;
  ASSERT_EQ(run("map " + input + " --start 5 --end 12 --strategy metascan" + kFast + "--trajectory " +
                    (d / "a.tum").string() + " --report " + (d / "a.json").string() + " --csv " +
                    (d / "a.csv").string() + " --frames --out " + (d / "frames").string() + " --map " +
                    (d / "map.ply").string() + " --dump " + (d / "dump").string() + " --quiet",
                &out),
            0)
      << out;
  const auto rep = nlohmann::json::parse(slurp(d / "a.json"));
  ASSERT_EQ(rep["scans"].size(), 8u);
  for (const auto& s : rep["scans"])
    for (const char* k : {"index", "accepted", "iterations", "rmse", "inlier_ratio", "time_ms"})
      EXPECT_TRUE(s.contains(k)) << k;
  EXPECT_TRUE(rep.contains("total_time_ms"));
  EXPECT_TRUE(fs::exists(d / "frames" / "scan005.frames"));
  EXPECT_TRUE(fs::exists(d / "map.ply"));
  EXPECT_TRUE(fs::exists(d / "dump" / "dump.rmd"));
  // Playback with the recorded profile: bit-identical trajectory file and poses.
  ASSERT_EQ(run("map " + (d / "dump").string() + " --trajectory " + (d / "b.tum").string() + " --report " +
                    (d / "b.json").string(),
                &out),
            0)
      << out;
  EXPECT_EQ(slurp(d / "a.tum"), slurp(d / "b.tum"));
  const auto rep2 = nlohmann::json::parse(slurp(d / "b.json"));
  EXPECT_EQ(rep2["playback"]["compared"], 8);
  EXPECT_EQ(rep2["playback"]["bit_identical"], 8);
  // A dump cut in the middle of its last records still plays, up to its last complete scan.
  const auto size = fs::file_size(d / "dump" / "dump.rmd");
  fs::create_directories(d / "cut");
  fs::copy_file(d / "dump" / "dump.rmd", d / "cut" / "dump.rmd.part");
  fs::resize_file(d / "cut" / "dump.rmd.part", size * 9 / 10);
  ASSERT_EQ(run("map " + (d / "cut").string() + " --report " + (d / "c.json").string(), &out), 0) << out;
  const auto rep3 = nlohmann::json::parse(slurp(d / "c.json"));
  EXPECT_GE(rep3["scans"].size(), 6u);
  EXPECT_LT(rep3["scans"].size(), 8u);
  fs::remove_all(d);
}

}  // namespace

namespace rescuemap {
namespace {

// profiles/map-default.yaml is `map --print-config` for the parameter structs'
// defaults (written from the schema), and reading it changes nothing.
TEST(MapCommand, DefaultProfileIsTheDefaults) {
  std::string plain, with_profile;
  ASSERT_EQ(run("map --print-config", &plain), 0) << plain;
  EXPECT_EQ(plain, slurp(fs::path(RESCUEMAP_SOURCE_DIR) / "profiles" / "map-default.yaml"));
  ASSERT_EQ(run(std::string("map --print-config --profile ") + RESCUEMAP_SOURCE_DIR + "/profiles/map-default.yaml",
                &with_profile),
            0)
      << with_profile;
  EXPECT_EQ(plain, with_profile);
}

}  // namespace
}  // namespace rescuemap
