// Runs the built `rescuemap eval` and checks its report, table and exit codes.

#include <sys/wait.h>

#include <cstdio>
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
#include "rescuemap/io/trajectory_io.hpp"

namespace rescuemap {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

using testing::CliRun;
using testing::slurp;
using TempDir = testing::CliTempDir;

CliRun run_eval(const TempDir& dir, const std::string& args) { return testing::run_rescuemap(dir, "eval " + args); }

json read_json(const fs::path& p) { return json::parse(slurp(p)); }

Trajectory wiggly(std::size_t n) {
  Trajectory t;
  Transform T = Transform::Identity();
  for (std::size_t i = 0; i < n; ++i) {
    t.stamps.push_back(static_cast<double>(i));
    t.poses.push_back(T);
    T = T * make_transform(rotation_from_rpy(0.02 * std::sin(i), 0.03, 0.3 * std::cos(0.7 * i)), {1.0, 0.2, 0.05});
  }
  return t;
}

TEST(EvalCommand, TumOffsetGivesKnownAteAndSe3AlignmentRemovesIt) {
  TempDir dir;
  const Trajectory ref = wiggly(12);
  Trajectory shifted = ref, moved = ref;
  const Transform S = make_transform(rotation_from_rpy(0.1, 0.2, 0.8), {4.0, -1.0, 0.5});
  for (auto& T : shifted.poses) T = make_transform(Eigen::Matrix3d::Identity(), {0.0, 0.3, 0.0}) * T;
  for (auto& T : moved.poses) T = S * T;
  write_tum(dir / "ref.tum", ref);
  write_tum(dir / "shifted.tum", shifted);
  write_tum(dir / "moved.tum", moved);

  CliRun r = run_eval(dir, "--reference '" + (dir / "ref.tum").string() + "' --estimate '" +
                            (dir / "shifted.tum").string() + "' --report '" + (dir / "a.json").string() + "'");
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.out.find("ATE translation"), std::string::npos);
  json j = read_json(dir / "a.json");
  EXPECT_EQ(j["pairs"], 12);
  EXPECT_NEAR(j["ate_rmse_m"].get<double>(), 0.3, 1e-5);
  EXPECT_NEAR(j["ate_max_m"].get<double>(), 0.3, 1e-5);
  EXPECT_NEAR(j["rot_rmse_deg"].get<double>(), 0.0, 1e-3);
  EXPECT_NEAR(j["rpe_trans_rmse_m"].get<double>(), 0.0, 1e-5);
  EXPECT_NEAR(j["rpe_rot_rmse_deg"].get<double>(), 0.0, 1e-3);

  r = run_eval(dir, "--reference '" + (dir / "ref.tum").string() + "' --estimate '" + (dir / "moved.tum").string() +
                        "' --align se3 --delta 2 --per-pose --report '" + (dir / "b.json").string() + "'");
  ASSERT_EQ(r.code, 0) << r.err;
  j = read_json(dir / "b.json");
  EXPECT_EQ(j["alignment"], "se3");
  EXPECT_EQ(j["rpe_pairs"], 10);
  EXPECT_LT(j["ate_rmse_m"].get<double>(), 1e-4);
  EXPECT_LT(j["rot_rmse_deg"].get<double>(), 1e-2);
  EXPECT_EQ(j["per_pose"].size(), 12u);
}

TEST(EvalCommand, ReferenceFrames2009AgainstPoseFilesMatchTheDataReadme) {
  REQUIRE_DATA("3dtk_dat/reference_frames_2009/scan001.frames");
  TempDir dir;
  const fs::path data = rescuemap::testing::data_dir() / "3dtk_dat";
  const CliRun r = run_eval(dir, "--reference '" + (data / "reference_frames_2009").string() + "' --estimate '" +
                                  data.string() + "' --report '" + (dir / "r.json").string() + "'");
  ASSERT_EQ(r.code, 0) << r.err;
  const json j = read_json(dir / "r.json");
  // ../shared/data/README.md: the last .frames line differs from .pose by
  // 0 / 0.7 / 0.8 deg and 0 / 1.7 / 0.4 cm for scans 000 / 001 / 002.
  EXPECT_EQ(j["pairs"], 3);
  EXPECT_NEAR(j["ate_max_m"].get<double>(), 0.017, 0.003);
  EXPECT_NEAR(j["rot_max_deg"].get<double>(), 0.8, 0.15);
}

TEST(EvalCommand, BunConfAgainstItselfIsZero) {
  REQUIRE_DATA("stanford_bunny/bun.conf");
  TempDir dir;
  const std::string conf = (rescuemap::testing::data_dir() / "stanford_bunny" / "bun.conf").string();
  const CliRun r = run_eval(dir, "--reference '" + conf + "' --estimate '" + conf + "' --association index --report '" +
                                  (dir / "r.json").string() + "'");
  ASSERT_EQ(r.code, 0) << r.err;
  const json j = read_json(dir / "r.json");
  EXPECT_EQ(j["pairs"], 10);
  EXPECT_EQ(j["ate_max_m"].get<double>(), 0.0);
}

TEST(EvalCommand, BadInputExitsWith2AndSaysWhy) {
  TempDir dir;
  write_tum(dir / "ok.tum", wiggly(5));
  std::ofstream(dir / "bad.tum") << "0 0 0 0 0 0 0 1\n1 0 0 zero 0 0 0 1\n";
  const std::string ok = "'" + (dir / "ok.tum").string() + "'";

  CliRun r = run_eval(dir, "--reference " + ok + " --estimate '" + (dir / "absent.tum").string() + "'");
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("absent.tum"), std::string::npos) << r.err;

  r = run_eval(dir, "--reference " + ok + " --estimate '" + (dir / "bad.tum").string() + "'");
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("bad.tum:2"), std::string::npos) << r.err;

  r = run_eval(dir, "--reference " + ok + " --estimate " + ok + " --align sim3");
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("none, se3"), std::string::npos) << r.err;

  r = run_eval(dir, "--reference " + ok + " --estimate " + ok + " --delta 0");
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("rpe_delta"), std::string::npos) << r.err;

  r = run_eval(dir, "--estimate " + ok);
  EXPECT_EQ(r.code, 2);

  r = run_eval(dir, "--map-quality --scans '" + (dir / "nothing").string() + "'");
  EXPECT_EQ(r.code, 2);
}

// Two numbered PLY scans of a room corner, in their own frames, and their poses.
void write_corner_scans(const TempDir& dir, Trajectory& truth) {
  std::mt19937 rng(3);
  std::uniform_real_distribution<float> u(-2.0f, 2.0f), h(0.0f, 2.0f);
  std::normal_distribution<float> noise(0.0f, 0.003f);
  fs::create_directories(dir / "scans");
  for (int s = 0; s < 2; ++s) {
    const Transform T = make_transform(rotation_from_rpy(0.0, 0.0, 0.4 * s), {0.5 * s, 0.3 * s, 0.2});
    PointCloud c;
    for (int i = 0; i < 1500; ++i) {
      c.points.emplace_back(u(rng), u(rng), noise(rng));
      c.points.emplace_back(2.0f + noise(rng), u(rng), h(rng));
      c.points.emplace_back(u(rng), 2.0f + noise(rng), h(rng));
    }
    transform_in_place(T.inverse(), c.points);
    write_cloud(dir / ("scans/scan00" + std::to_string(s) + ".ply"), c);
    truth.stamps.push_back(s);
    truth.poses.push_back(T);
  }
}

TEST(EvalCommand, MapQualityPrefersTheRightPoses) {
  TempDir dir;
  Trajectory truth;
  write_corner_scans(dir, truth);
  Trajectory off = truth;
  off.poses[1].pretranslate(Eigen::Vector3d(0.05, 0.05, 0.05));
  write_tum(dir / "truth.tum", truth);
  write_tum(dir / "off.tum", off);
  const std::string scans = "'" + (dir / "scans").string() + "'";
  CliRun r = run_eval(dir, "--map-quality --scans " + scans + " --trajectory '" + (dir / "truth.tum").string() +
                            "' --threads 2 --top-view '" + (dir / "top.png").string() + "' --report '" +
                            (dir / "good.json").string() + "'");
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.out.find("mean map entropy"), std::string::npos);
  EXPECT_TRUE(fs::file_size(dir / "top.png") > 1000);
  r = run_eval(dir, "--map-quality --scans " + scans + " --trajectory '" + (dir / "off.tum").string() +
                        "' --report '" + (dir / "bad.json").string() + "'");
  ASSERT_EQ(r.code, 0) << r.err;
  const json good = read_json(dir / "good.json"), bad = read_json(dir / "bad.json");
  EXPECT_EQ(good["scans"], 2);
  EXPECT_EQ(good["map_points"], 9000);
  EXPECT_LT(good["mean_map_entropy"].get<double>(), bad["mean_map_entropy"].get<double>());
  EXPECT_LT(good["plane_residual_median_m"].get<double>(), 0.01);
  EXPECT_GT(bad["plane_residual_median_m"].get<double>(), 0.02);
  EXPECT_EQ(good["per_scan"].size(), 2u);

  // A trajectory that fits neither by number nor by count is refused.
  Trajectory three = truth;
  three.stamps = {10, 11, 12};
  three.poses.push_back(Transform::Identity());
  write_tum(dir / "three.tum", three);
  r = run_eval(dir, "--map-quality --scans " + scans + " --trajectory '" + (dir / "three.tum").string() + "'");
  EXPECT_EQ(r.code, 2);
}

TEST(EvalCommand, MapQualityOnRealScansIsBetterWithThePoseFiles) {
  REQUIRE_DATA("3dtk_dat/scan001.3d");
  TempDir dir;
  const fs::path data = rescuemap::testing::data_dir() / "3dtk_dat";
  Trajectory identity;
  identity.stamps = {0, 1};
  identity.poses = {Transform::Identity(), Transform::Identity()};
  write_tum(dir / "identity.tum", identity);
  const std::string common = "--map-quality --scans '" + data.string() +
                             "' --start 0 --end 1 --min-range 0.5 --max-range 30 --sample-step 50 --threads 2";
  CliRun r = run_eval(dir, common + " --report '" + (dir / "pose.json").string() + "'");
  ASSERT_EQ(r.code, 0) << r.err;
  r = run_eval(dir, common + " --trajectory '" + (dir / "identity.tum").string() + "' --report '" +
                        (dir / "identity.json").string() + "'");
  ASSERT_EQ(r.code, 0) << r.err;
  const json with_pose = read_json(dir / "pose.json"), without = read_json(dir / "identity.json");
  EXPECT_LT(with_pose["plane_residual_median_m"].get<double>(), without["plane_residual_median_m"].get<double>());
  EXPECT_LT(with_pose["mean_map_entropy"].get<double>(), without["mean_map_entropy"].get<double>());
}

}  // namespace
}  // namespace rescuemap

namespace rescuemap {
namespace {

// Issue 12's figures on hannover1 000–214 (two folders joined as one run): the
// shipped outdoor profile maps it with online loop closing, every scan accepted,
// and the map no longer doubles where the robot comes back. 3DTK's LUM gets
// 0.129 m / 2 broken on the same 51 pairs, its sequential ICP 0.777 m / 47.
// Release pass only (about a minute; left out under the sanitizers).
TEST(EvalCommand, Hannover214LoopsCloseOnTheRevisits) {
  REQUIRE_DATA("hannover1_scans066-214/scan214.asc");
  REQUIRE_DATA("hannover1_3dtk_lum/revisits_000-214.txt");
  TempDir dir;
  const fs::path scans = dir.path() / "h215";
  fs::create_directories(scans);
  for (const char* sub : {"hannover1_scans000-065", "hannover1_scans066-214"})
    for (const auto& e : fs::directory_iterator(testing::data_dir() / sub))
      if (e.path().extension() == ".asc" || e.path().extension() == ".pose")
        fs::create_symlink(e.path(), scans / e.path().filename());
  // The default settings, no profile (issue 12: "defaults that carry").
  const CliRun m = testing::run_rescuemap(dir, "map " + scans.string() + " --trajectory " +
                                                   (dir.path() / "h.tum").string() + " --report " +
                                                   (dir.path() / "h.json").string() + " --quiet");
  ASSERT_EQ(m.code, 0) << m.out;
  const json rep = read_json(dir.path() / "h.json");
  EXPECT_EQ(rep["rejected"].get<int>(), 0);  // incl. 154 and 155 after on-the-spot turns
  EXPECT_GE(rep["loop"]["closures"].get<int>(), 1);
  // A closure moves the map's points with their scans (MapStore::move_points) instead of
  // re-merging every scan (1.5-1.8 s on a loaded machine): the correction stays well
  // under a second even where CI runs two tests at once.
  for (const json& s : rep["scans"]) {
    if (!s["loop_closed"].get<bool>()) continue;
    std::printf("  closure at scan %d: %.0f ms in all, %.0f ms loop search and correction, %.0f ms correction, "
                "%.1f ms of it in the mapper's thread\n",
                s["index"].get<int>(), s["time_ms"].get<double>(), s["loop_ms"].get<double>(),
                s["loop_correct_ms"].get<double>(), s["loop_apply_ms"].get<double>());
    EXPECT_LT(s["loop_correct_ms"].get<double>(), 700.0);
    // ELCH and the graph ran beside the mapper: its thread only applied them.
    EXPECT_GT(s["loop_apply_ms"].get<double>(), 0.0);
    EXPECT_LT(s["loop_apply_ms"].get<double>(), s["loop_correct_ms"].get<double>());
  }
  const std::string pairs = (testing::data_dir() / "hannover1_3dtk_lum" / "revisits_000-214.txt").string();
  const CliRun e = run_eval(dir, "--revisits " + pairs + " --scans " + scans.string() + " --trajectory " +
                                     (dir.path() / "h.tum").string() + " --threads 2 --report " +
                                     (dir.path() / "e.json").string());
  ASSERT_EQ(e.code, 0) << e.out;
  const json ev = read_json(dir.path() / "e.json");
  std::printf("  hannover1 000-214: revisits %.4f m (%d broken), consecutive %.4f m\n",
              ev["revisit_mean_median_m"].get<double>(), ev["revisit_broken"].get<int>(),
              ev["consecutive_mean_median_m"].get<double>());
  EXPECT_EQ(ev["revisit_pairs"].get<int>(), 51);
  EXPECT_LE(ev["revisit_mean_median_m"].get<double>(), 0.14);
  EXPECT_LE(ev["revisit_broken"].get<int>(), 3);
  // Target 0.105 m; the defaults measure 0.1047-0.1051 m (docs/mapping.md), so the assertion leaves 1 mm.
  EXPECT_LE(ev["consecutive_mean_median_m"].get<double>(), 0.106);
  EXPECT_EQ(ev["consecutive_broken"].get<int>(), 0);
}


// hannover1's every n-th scan of 000..last (the two shared folders joined), renumbered 0, 1, ...
// as symbolic links in a new directory `scans`: the run of a robot that stops n times less often.
fs::path link_every_nth_scan(const fs::path& scans, int n, int last) {
  fs::create_directories(scans);
  for (int k = 0; n * k <= last; ++k) {
    const int o = n * k;
    const fs::path sub = testing::data_dir() / (o <= 65 ? "hannover1_scans000-065" : "hannover1_scans066-214");
    char from[16], to[16];
    std::snprintf(from, sizeof from, "scan%03d", o);
    std::snprintf(to, sizeof to, "scan%03d", k);
    for (const char* ext : {".asc", ".pose"})
      fs::create_symlink(sub / (std::string(from) + ext), scans / (std::string(to) + ext));
  }
  return scans;
}

// A robot that scans a third as often: hannover1's every third scan of 000-105 (steps
// of about 7 m, most of each scan beyond the map). At scan 25 (original 075) the metascan
// registration from the odometry ends in a local minimum below the 30 % share while the
// scan fits its predecessor; before the chain start (Mapper: the last accepted scan as a
// second start) it was rejected, the map stopped growing and 11 of 36 scans were lost
// (consecutive 0.29 m, 12 broken pairs). Release pass only (left out under the sanitizers).
TEST(EvalCommand, HannoverEveryThirdScanKeepsTheMapGrowingAfterALongStep) {
  REQUIRE_DATA("hannover1_scans066-214/scan105.asc");
  TempDir dir;
  const fs::path scans = link_every_nth_scan(dir.path() / "every3", 3, 105);
  const CliRun m = testing::run_rescuemap(dir, "map " + scans.string() + " --threads 2 --trajectory " +
                                                   (dir.path() / "t.tum").string() + " --report " +
                                                   (dir.path() / "r.json").string() + " --quiet");
  ASSERT_EQ(m.code, 0) << m.out;
  const json rep = read_json(dir.path() / "r.json");
  EXPECT_EQ(rep["rejected"].get<int>(), 0);
  int chained = 0;
  for (const json& s : rep["scans"])
    if (s["start"].get<std::string>().rfind("the chain", 0) == 0) ++chained;
  EXPECT_GE(chained, 1);  // the long step was taken from the chain
  // Consecutive consistency as pairwise registration's on the same scans (0.209 m, 2 broken).
  testing::write_text(dir.path() / "one.txt", "0 1 0\n");
  const CliRun e = run_eval(dir, "--revisits " + (dir.path() / "one.txt").string() + " --scans " + scans.string() +
                                     " --trajectory " + (dir.path() / "t.tum").string() + " --report " +
                                     (dir.path() / "e.json").string());
  ASSERT_EQ(e.code, 0) << e.out;
  const json ev = read_json(dir.path() / "e.json");
  std::printf("  hannover1 every third scan of 000-105: consecutive %.4f m (%d broken), %d scans from the chain\n",
              ev["consecutive_mean_median_m"].get<double>(), ev["consecutive_broken"].get<int>(), chained);
  EXPECT_LE(ev["consecutive_mean_median_m"].get<double>(), 0.23);
  EXPECT_LE(ev["consecutive_broken"].get<int>(), 3);
}

// A robot that scans a quarter as often: hannover1's every fourth scan of 000-120 (steps of
// about 10 m), with the share bound lowered to 0.2 (at the default 0.3 these scans overlap
// too little: docs/mapping.md "The bridge"). Scans 19 and 24 (original 076 and 096) fall
// short of the bound on a long step into new ground; before the bridge the map then ended
// behind the robot and 12 of 31 scans were lost (consecutive 0.369 m, 18 broken). With the
// bridge the next scan is placed by the rejected one: 2 lost, consecutive 0.280 m, 9 broken.
// Release pass only (left out under the sanitizers).
TEST(EvalCommand, HannoverEveryFourthScanCrossesAShortfallByTheBridge) {
  REQUIRE_DATA("hannover1_scans066-214/scan120.asc");
  TempDir dir;
  const fs::path scans = link_every_nth_scan(dir.path() / "every4", 4, 120);
  testing::write_text(dir.path() / "one.txt", "0 1 0\n");
  struct Run {
    int rejected = 0, bridged = 0;
    double consecutive = 0.0;
  };
  auto run = [&](const std::string& bridge) {
    const std::string tag = "b" + bridge;
    const CliRun m = testing::run_rescuemap(
        dir, "map " + scans.string() + " --threads 2 --set rejection.min_inlier_ratio=0.2 --set rejection.bridge=" +
                 bridge + " --trajectory " + (dir.path() / (tag + ".tum")).string() + " --report " +
                 (dir.path() / (tag + ".json")).string() + " --quiet");
    EXPECT_EQ(m.code, 0) << m.out;
    const json rep = read_json(dir.path() / (tag + ".json"));
    Run r;
    r.rejected = rep["rejected"].get<int>();
    for (const json& s : rep["scans"])
      if (s["start"].get<std::string>().rfind("the bridge", 0) == 0) ++r.bridged;
    const CliRun e = run_eval(dir, "--revisits " + (dir.path() / "one.txt").string() + " --scans " + scans.string() +
                                       " --trajectory " + (dir.path() / (tag + ".tum")).string() + " --report " +
                                       (dir.path() / (tag + "e.json")).string());
    EXPECT_EQ(e.code, 0) << e.out;
    r.consecutive = read_json(dir.path() / (tag + "e.json"))["consecutive_mean_median_m"].get<double>();
    std::printf("  hannover1 every fourth scan of 000-120, bridge %s: %d rejected, %d bridged, consecutive %.4f m\n",
                bridge.c_str(), r.rejected, r.bridged, r.consecutive);
    return r;
  };
  const Run with = run("true"), without = run("false");
  EXPECT_GE(with.bridged, 1);
  EXPECT_LE(with.rejected, 3);
  EXPECT_EQ(without.bridged, 0);
  EXPECT_GE(without.rejected, 8);  // the run is lost after the first shortfall
  EXPECT_LT(with.consecutive, without.consecutive - 0.04);
}

}  // namespace
}  // namespace rescuemap
