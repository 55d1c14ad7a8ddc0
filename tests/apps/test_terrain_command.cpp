// `rescuemap terrain`: outputs, inputs (map cloud, dump), bad robot profiles.

#include <gtest/gtest.h>

#include <sys/stat.h>

#include <cmath>
#include <filesystem>
#include <string>

#include <nlohmann/json.hpp>

#include "apps/cli_test_util.hpp"
#include "rescuemap/core/transform.hpp"
#include "rescuemap/io/dump.hpp"
#include "rescuemap/terrain/terrain_schema.hpp"

using namespace rescuemap;
using namespace rescuemap::testing;

namespace {

// A 2 m × 2 m floor in 2.5 cm steps with a 0.5 m high box on its east half's middle.
std::string floor_and_box_xyz() {
  std::string s;
  for (int j = 0; j < 80; ++j)
    for (int i = 0; i < 80; ++i) {
      const double x = 0.0125 + 0.025 * i, y = 0.0125 + 0.025 * j;
      const bool box = x > 1.2 && x < 1.6 && y > 0.8 && y < 1.2;
      s += std::to_string(x) + " " + std::to_string(y) + " " + (box ? "0.5" : "0.0") + "\n";
    }
  return s;
}

// A floor ring from 0.3 to 1.46 m around a scanner at the scan origin (the ground under
// and near it unseen), in the scan frame, one scan at the identity pose.
void add_floor_ring(PointCloud& cloud) {
  for (int i = 0; i < 360; ++i)
    for (int k = 0; k < 30; ++k) {
      const double a = 2.0 * M_PI * i / 360.0, r = 0.3 + 0.04 * k;
      cloud.points.emplace_back(static_cast<float>(r * std::cos(a)), static_cast<float>(r * std::sin(a)), 0.0f);
    }
}

void write_floor_ring_dump(const std::filesystem::path& path) {
  DumpWriter w(path);
  DumpScan scan;
  scan.index = 0;
  add_floor_ring(scan.cloud);
  scan.T_odom_scan = Transform::Identity();
  w.write_scan(scan);
  w.close();
}

nlohmann::json terrain_json(const std::filesystem::path& p) { return nlohmann::json::parse(rescuemap::testing::slurp(p)); }

}  // namespace

TEST(TerrainCommand, MapCloudGivesAllOutputs) {
  CliTempDir dir("terrain_map");
  write_text(dir / "map.xyz", floor_and_box_xyz());
  write_text(dir / "robot.yaml", "robot:\n  max_step_height: 0.1\n  footprint_radius: 0.2\n");
  const CliRun r = run_rescuemap(dir, "terrain '" + (dir / "map.xyz").string() + "' --robot '" +
                                          (dir / "robot.yaml").string() + "' --out '" + (dir / "out").string() + "'");
  ASSERT_EQ(r.code, 0) << r.err;
  for (const char* f : {"elevation.png", "traversability.png", "traversability.pgm", "traversability.yaml",
                        "terrain.raw", "terrain.hdr", "terrain.json", "occupancy.bt", "occupancy.ot"})
    EXPECT_TRUE(std::filesystem::exists(dir / "out" / f)) << f;
  const nlohmann::json j = terrain_json(dir / "out" / "terrain.json");
  const int nx = j["grid"]["nx"], ny = j["grid"]["ny"];
  EXPECT_EQ(nx, 40 + 2 * 4);  // 2 m of 5 cm cells and 4 padding cells each side
  EXPECT_EQ(ny, 48);
  EXPECT_EQ(j["elevation"]["known_cells"], 1600);
  EXPECT_GT(j["classes"]["free"]["cells"].get<int>(), 100);
  // The box and a footprint (0.2 m) around it are blocked: at least (0.4 + 2·0.2)² m².
  EXPECT_GT(j["classes"]["blocked"]["area_m2"].get<double>(), 0.6);
  EXPECT_EQ(j["octomap"]["free_space_by_ray_casting"], false);
  EXPECT_EQ(j["robot"]["max_step_height_m"], 0.1);
  // The raw grid is 11 float32 bands; the PGM is nx × ny bytes after its header.
  EXPECT_EQ(std::filesystem::file_size(dir / "out" / "terrain.raw"), 11u * 4u * static_cast<unsigned>(nx * ny));
  const std::string pgm = rescuemap::testing::slurp(dir / "out" / "traversability.pgm");
  EXPECT_EQ(pgm.rfind("P5\n", 0), 0u);
  EXPECT_NE(pgm.find(std::to_string(nx) + " " + std::to_string(ny) + "\n255\n"), std::string::npos);
  const std::string yaml = rescuemap::testing::slurp(dir / "out" / "traversability.yaml");
  EXPECT_NE(yaml.find("image: traversability.pgm"), std::string::npos);
  EXPECT_NE(yaml.find("resolution: 0.05"), std::string::npos);
  EXPECT_NE(rescuemap::testing::slurp(dir / "out" / "terrain.hdr").find("samples = " + std::to_string(nx)), std::string::npos);
}

TEST(TerrainCommand, DumpScansRayCastFreeSpace) {
  CliTempDir dir("terrain_dump");
  {
    DumpWriter w(dir / "run");
    for (int s = 0; s < 2; ++s) {
      DumpScan scan;
      scan.index = s;
      // A floor ring around the scanner and a wall 1.5 m ahead, in the scan frame (sensor 0.4 m up).
      add_floor_ring(scan.cloud);
      for (int j = 0; j < 40; ++j)
        for (int k = 0; k < 20; ++k)
          scan.cloud.points.emplace_back(1.5f, -0.8f + 0.04f * j, 0.04f * k);
      scan.T_odom_scan = Transform::Identity();
      scan.T_odom_scan.translation() = Eigen::Vector3d(0.2 * s, 0.0, 0.0);
      w.write_scan(scan);
    }
    w.close();
  }
  const CliRun r = run_rescuemap(dir, "terrain '" + (dir / "run").string() + "' --sensor-in-scan 0 0 0.4 --out '" +
                                          (dir / "out").string() + "'");
  ASSERT_EQ(r.code, 0) << r.err;
  const nlohmann::json j = terrain_json(dir / "out" / "terrain.json");
  EXPECT_EQ(j["input"]["kind"], "dump");
  EXPECT_EQ(j["input"]["scans"], 2);
  EXPECT_EQ(j["octomap"]["free_space_by_ray_casting"], true);
  EXPECT_GT(j["octomap"]["free_leaves"].get<int>(), 0);
  EXPECT_GT(j["classes"]["blocked"]["cells"].get<int>(), 0);  // the wall
  EXPECT_GT(j["classes"]["free"]["cells"].get<int>(), 0);     // the floor
}

TEST(TerrainCommand, WarnsWhenNoReturnComesDownFromTheSensorOrigin) {
  // The same floor seen from an origin at floor level (a scan frame on the ground,
  // as 3DTK's hannover1): no return comes down onto a surface, the command warns and
  // names the flag; from 0.4 m up it does not.
  CliTempDir dir("terrain_origin");
  write_floor_ring_dump(dir / "run");
  const std::string base = "terrain '" + (dir / "run").string() + "' --no-octomap ";
  const CliRun ground = run_rescuemap(dir, base + "--sensor-in-scan 0 0 0 --out '" + (dir / "a").string() + "'");
  ASSERT_EQ(ground.code, 0) << ground.err;
  EXPECT_NE(ground.err.find("warning: only 0.0 % of the returns came down"), std::string::npos) << ground.err;
  EXPECT_NE(ground.err.find("--sensor-in-scan"), std::string::npos) << ground.err;
  EXPECT_DOUBLE_EQ(terrain_json(dir / "a" / "terrain.json")["input"]["returns_from_above_share"].get<double>(), 0.0);
  const CliRun up = run_rescuemap(dir, base + "--sensor-in-scan 0 0 0.4 --out '" + (dir / "b").string() + "'");
  ASSERT_EQ(up.code, 0) << up.err;
  EXPECT_EQ(up.err.find("warning"), std::string::npos) << up.err;
  EXPECT_DOUBLE_EQ(terrain_json(dir / "b" / "terrain.json")["input"]["returns_from_above_share"].get<double>(), 1.0);
}

TEST(TerrainCommand, EmptyAndOneScanRunsAreAllUnknownNotACrash) {
  CliTempDir dir("terrain_empty");
  {
    DumpWriter empty(dir / "empty");
    empty.close();
    DumpWriter one(dir / "one");
    DumpScan scan;
    scan.cloud.points = {{1.0f, 0.0f, 0.0f}, {1.05f, 0.0f, 0.0f}};  // one scan that saw two points
    one.write_scan(scan);
    one.close();
  }
  for (const char* run : {"empty", "one"}) {
    const std::string out = (dir / (std::string(run) + "_out")).string();
    const CliRun r = run_rescuemap(dir, "terrain '" + (dir / run).string() + "' --out '" + out + "'");
    ASSERT_EQ(r.code, 0) << run << ": " << r.err;
    const nlohmann::json j = terrain_json(std::filesystem::path(out) / "terrain.json");
    EXPECT_EQ(j["classes"]["free"]["cells"], 0) << run;
    EXPECT_EQ(j["classes"]["risky"]["cells"], 0) << run;
    EXPECT_EQ(j["classes"]["blocked"]["cells"], 0) << run;
    EXPECT_GT(j["classes"]["unknown"]["cells"].get<int>(), 0) << run;
    EXPECT_TRUE(std::filesystem::exists(std::filesystem::path(out) / "traversability.png")) << run;
    EXPECT_TRUE(std::filesystem::exists(std::filesystem::path(out) / "occupancy.bt")) << run;
  }
  // An empty cloud file is bad input: refused with its name, exit 2.
  write_text(dir / "empty.xyz", "");
  const CliRun r = run_rescuemap(dir, "terrain '" + (dir / "empty.xyz").string() + "' --out '" + (dir / "x").string() + "'");
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("empty.xyz"), std::string::npos) << r.err;
}

TEST(TerrainCommand, BadRobotProfilesAreRefused) {
  CliTempDir dir("terrain_bad");
  write_text(dir / "map.xyz", floor_and_box_xyz());
  const std::string args = " --out '" + (dir / "out").string() + "' '" + (dir / "map.xyz").string() + "'";
  write_text(dir / "steep.yaml", "robot:\n  max_slope_deg: 95\n");
  CliRun r = run_rescuemap(dir, "terrain --robot '" + (dir / "steep.yaml").string() + "'" + args);
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("robot.max_slope_deg = 95 is out of range [1, 80]"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("steep.yaml"), std::string::npos) << r.err;
  write_text(dir / "typo.yaml", "robot:\n  max_step_height: 0.1\n  wheel_size: 3\n");
  r = run_rescuemap(dir, "terrain --robot '" + (dir / "typo.yaml").string() + "'" + args);
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("typo.yaml:3"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("unknown key 'robot.wheel_size'"), std::string::npos) << r.err;
  write_text(dir / "word.yaml", "max_step_height: high\n");
  r = run_rescuemap(dir, "terrain --robot '" + (dir / "word.yaml").string() + "'" + args);
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("word.yaml:1"), std::string::npos) << r.err;
  write_text(dir / "belly.yaml", "ground_clearance: 0.6\nheight: 0.5\n");
  r = run_rescuemap(dir, "terrain --robot '" + (dir / "belly.yaml").string() + "'" + args);
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("ground_clearance"), std::string::npos) << r.err;
  // The shipped profiles load.
  for (const char* p : {"robot-kurt3d.yaml", "robot-tracked-large.yaml"}) {
    r = run_rescuemap(dir, std::string("terrain --no-octomap --robot '") + RESCUEMAP_SOURCE_DIR + "/profiles/" + p + "'" + args);
    EXPECT_EQ(r.code, 0) << p << ": " << r.err;
  }
}

TEST(TerrainCommand, RemoveDynamicDropsWhatOtherScansSawThrough) {
  CliTempDir dir("terrain_dynamic");
  // Three stops 0.5 m apart along y, each seeing a floor and a wall 3 m ahead (scan
  // frame, sensor 0.4 m up); the first also sees a person-sized panel 1.5 m ahead,
  // gone when the others look through that place at the wall.
  const int person_points = 6 * 41;
  {
    DumpWriter w(dir / "run");
    for (int s = 0; s < 3; ++s) {
      DumpScan scan;
      scan.index = s;
      const double y0 = 0.5 * (s - 1);
      for (int i = 0; i < 120; ++i)
        for (int k = 0; k < 60; ++k)
          scan.cloud.points.emplace_back(static_cast<float>(0.3 + 0.045 * k), static_cast<float>(-1.5 + 0.025 * i - y0),
                                         0.0f);
      for (int j = 0; j < 100; ++j)
        for (int k = 0; k < 40; ++k)
          scan.cloud.points.emplace_back(3.0f, static_cast<float>(-1.2 + 0.025 * j - y0), static_cast<float>(0.02 * k));
      if (s == 0)
        for (int j = 0; j < 6; ++j)
          for (int k = 0; k < 41; ++k)
            scan.cloud.points.emplace_back(1.5f, static_cast<float>(-0.0625 + 0.025 * j - y0),
                                           static_cast<float>(0.04 * k));
      scan.T_odom_scan = Transform::Identity();
      scan.T_odom_scan.translation() = Eigen::Vector3d(0.0, y0, 0.0);
      w.write_scan(scan);
    }
    w.close();
  }
  const std::string base = "terrain '" + (dir / "run").string() + "' --sensor-in-scan 0 0 0.4 --no-octomap --out '";
  const CliRun kept = run_rescuemap(dir, base + (dir / "kept").string() + "'");
  ASSERT_EQ(kept.code, 0) << kept.err;
  EXPECT_EQ(terrain_json(dir / "kept" / "terrain.json")["dynamic_points"]["filtered"], false);

  const CliRun r = run_rescuemap(dir, base + (dir / "out").string() + "' --remove-dynamic --threads 2");
  ASSERT_EQ(r.code, 0) << r.err;
  const nlohmann::json d = terrain_json(dir / "out" / "terrain.json")["dynamic_points"];
  EXPECT_EQ(d["filtered"], true);
  // The panel's points below the beams' reach (z < 0.78 m: the beams to the wall top)
  // go; the floor and the wall stay.
  const int removed = d["points_removed"].get<int>();
  EXPECT_GE(removed, person_points / 4);
  EXPECT_LE(removed, person_points);
  EXPECT_NE(r.out.find("removed as dynamic"), std::string::npos) << r.out;

  const CliRun bad = run_rescuemap(dir, base + (dir / "bad").string() + "' --remove-dynamic --dynamic-margin -1");
  EXPECT_EQ(bad.code, 2);
  EXPECT_NE(bad.err.find("--dynamic-margin"), std::string::npos) << bad.err;
}

TEST(TerrainCommand, StandRadiusFillsTheGroundUnderEachStop) {
  // A floor ring from 0.3 m around the scanner: the ground under the robot unseen.
  CliTempDir dir("terrain_stand");
  write_floor_ring_dump(dir / "run");
  const std::string base = "terrain '" + (dir / "run").string() + "' --no-octomap --sensor-in-scan 0 0 0.4 ";
  const CliRun off = run_rescuemap(dir, base + "--out '" + (dir / "off").string() + "'");
  ASSERT_EQ(off.code, 0) << off.err;
  const nlohmann::json a = terrain_json(dir / "off" / "terrain.json");
  EXPECT_EQ(a["stand_footprints"]["cells_filled"], 0);
  // The free-space ceilings are on by default; no beam passes low over the unseen disc.
  EXPECT_DOUBLE_EQ(a["unseen_drops"]["ceiling_walk_m"].get<double>(), 1.0);
  EXPECT_EQ(a["unseen_drops"]["cells"], 0);
  const CliRun bad_walk = run_rescuemap(dir, base + "--ceiling-walk -1 --out '" + (dir / "bad3").string() + "'");
  EXPECT_EQ(bad_walk.code, 2);
  EXPECT_NE(bad_walk.err.find("--ceiling-walk"), std::string::npos) << bad_walk.err;
  const CliRun on = run_rescuemap(dir, base + "--stand-radius 0.25 --out '" + (dir / "on").string() + "'");
  ASSERT_EQ(on.code, 0) << on.err;
  const nlohmann::json b = terrain_json(dir / "on" / "terrain.json");
  EXPECT_GT(b["stand_footprints"]["cells_filled"].get<int>(), 50);  // π · 0.25² / 0.05² = 79 cells, less the seen ones
  EXPECT_GT(b["classes"]["free"]["cells"].get<int>(), a["classes"]["free"]["cells"].get<int>());
  const CliRun bad = run_rescuemap(dir, base + "--stand-radius -1 --out '" + (dir / "bad").string() + "'");
  EXPECT_EQ(bad.code, 2);
  EXPECT_NE(bad.err.find("--stand-radius"), std::string::npos) << bad.err;
  const CliRun frac = run_rescuemap(dir, base + "--free-known-fraction 0.75 --out '" + (dir / "frac").string() + "'");
  ASSERT_EQ(frac.code, 0) << frac.err;
  EXPECT_DOUBLE_EQ(terrain_json(dir / "frac" / "terrain.json")["robot"]["free_known_fraction"].get<double>(), 0.75);
  const CliRun bad_frac = run_rescuemap(dir, base + "--free-known-fraction 0 --out '" + (dir / "bad2").string() + "'");
  EXPECT_EQ(bad_frac.code, 2);
  EXPECT_NE(bad_frac.err.find("--free-known-fraction"), std::string::npos) << bad_frac.err;
}

// The flags and --set are the TerrainParams keys (terrain_schema.hpp): --set reaches
// every key, over --robot and over the flags; terrain.json records every effective
// value; refusals name the flag and the key; a key the run would ignore does not exist.
TEST(TerrainCommand, SetReachesEveryKeyOverTheRobotProfileAndTheFlags) {
  CliTempDir dir("terrain_set");
  write_text(dir / "map.xyz", floor_and_box_xyz());
  const std::string base = "terrain --no-octomap '" + (dir / "map.xyz").string() + "' --robot '" +
                           RESCUEMAP_SOURCE_DIR + "/profiles/robot-kurt3d.yaml' ";
  const CliRun r = run_rescuemap(dir, base + "--cell 0.1 --set robot.max_step_height=0.2 --set elevation.cell_size=0.04 "
                                             "--set traversability.risky_fraction=0.6 --out '" + (dir / "a").string() + "'");
  ASSERT_EQ(r.code, 0) << r.err;
  const nlohmann::json j = terrain_json(dir / "a" / "terrain.json");
  EXPECT_DOUBLE_EQ(j["robot"]["max_step_height_m"].get<double>(), 0.2);          // over the profile's 0.12
  EXPECT_DOUBLE_EQ(j["settings"]["robot.max_slope_deg"].get<double>(), 25.0);    // the profile's
  EXPECT_DOUBLE_EQ(j["settings"]["elevation.cell_size"].get<double>(), 0.04);    // --set after --cell
  EXPECT_DOUBLE_EQ(j["settings"]["traversability.risky_fraction"].get<double>(), 0.6);
  EXPECT_EQ(j["settings"]["octomap.enabled"].get<bool>(), false);                // --no-octomap
  ASSERT_EQ(j["settings"].size(), terrain_schema().fields().size());             // every key of docs/config.md's table
  for (const config::Field& f : terrain_schema().fields()) EXPECT_TRUE(j["settings"].contains(f.key)) << f.key;
  EXPECT_NEAR(j["grid"]["cell_size_m"].get<double>(), 0.04, 1e-12);

  const CliRun range = run_rescuemap(dir, base + "--set traversability.risky_fraction=2 --out '" + (dir / "b").string() + "'");
  EXPECT_EQ(range.code, 2);
  EXPECT_NE(range.err.find("--set: traversability.risky_fraction = 2 is out of range [0.05, 1]"), std::string::npos)
      << range.err;
  const CliRun flag = run_rescuemap(dir, base + "--ceiling-walk -1 --out '" + (dir / "c").string() + "'");
  EXPECT_EQ(flag.code, 2);
  EXPECT_NE(flag.err.find("--ceiling-walk: elevation.ceiling_walk = -1 is out of range"), std::string::npos) << flag.err;
  const CliRun gap = run_rescuemap(dir, base + "--set elevation.overhang_gap=0.3 --out '" + (dir / "d").string() + "'");
  EXPECT_EQ(gap.code, 2);
  EXPECT_NE(gap.err.find("unknown key 'elevation.overhang_gap'"), std::string::npos) << gap.err;
  const CliRun word = run_rescuemap(dir, base + "--set dynamic.enabled=maybe --out '" + (dir / "e").string() + "'");
  EXPECT_EQ(word.code, 2);
  EXPECT_NE(word.err.find("'dynamic.enabled' needs true or false"), std::string::npos) << word.err;
  EXPECT_FALSE(std::filesystem::exists(dir / "b" / "terrain.json"));  // refused before anything is written
}

// --print-config writes the effective settings as a terrain profile that --profile reads
// back to itself; a robot profile is a terrain profile too; FIFOs are refused, not read
// (no hang); MAP_OR_RUN and --out are required unless --print-config.
TEST(TerrainCommand, PrintConfigIsAProfileThatReadsBack) {
  CliTempDir dir("terrain_profile");
  const std::string robot = std::string(RESCUEMAP_SOURCE_DIR) + "/profiles/robot-tracked-large.yaml";
  const CliRun p = run_rescuemap(dir, "terrain --print-config --robot '" + robot + "' --cell 0.1 --set grid.pad=7");
  ASSERT_EQ(p.code, 0) << p.err;
  for (const char* want : {"\nrobot: ", "  max_step_height: 0.2 ", "\nelevation: ", "  cell_size: 0.1 ", "  pad: 7 "})
    EXPECT_NE(p.out.find(want), std::string::npos) << want << "\n" << p.out;
  write_text(dir / "t.yaml", p.out);
  const CliRun again = run_rescuemap(dir, "terrain --print-config --profile '" + (dir / "t.yaml").string() + "'");
  ASSERT_EQ(again.code, 0) << again.err;
  EXPECT_EQ(again.out, p.out);
  // A robot profile read as a terrain profile: its robot, the rest the defaults.
  const CliRun r = run_rescuemap(dir, "terrain --print-config --profile '" + robot + "'");
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.out.find("  height: 0.7 "), std::string::npos) << r.out;
  write_text(dir / "bad.yaml", "elevation:\n  cell_size: 50\n");
  const CliRun bad = run_rescuemap(dir, "terrain --print-config --profile '" + (dir / "bad.yaml").string() + "'");
  EXPECT_EQ(bad.code, 2);
  EXPECT_NE(bad.err.find("bad.yaml:2"), std::string::npos) << bad.err;
  EXPECT_NE(bad.err.find("elevation.cell_size = 50 is out of range [0.005, 10]"), std::string::npos) << bad.err;

  const std::filesystem::path fifo = dir / "fifo";
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
  for (const char* flag : {"--robot", "--profile"}) {
    const CliRun f = run_rescuemap(dir, std::string("terrain --print-config ") + flag + " '" + fifo.string() + "'");
    EXPECT_EQ(f.code, 2) << flag;
    EXPECT_NE(f.err.find("FIFO"), std::string::npos) << flag << ": " << f.err;
  }
  const CliRun no_in = run_rescuemap(dir, "terrain --out '" + (dir / "o").string() + "'");
  EXPECT_EQ(no_in.code, 2);
  EXPECT_NE(no_in.err.find("MAP_OR_RUN is required"), std::string::npos) << no_in.err;
  write_text(dir / "map.xyz", floor_and_box_xyz());
  const CliRun no_out = run_rescuemap(dir, "terrain '" + (dir / "map.xyz").string() + "'");
  EXPECT_EQ(no_out.code, 2);
  EXPECT_NE(no_out.err.find("--out DIR is required"), std::string::npos) << no_out.err;
}
