// info, map and convert on ROS bags made from a simulator run by Debian's
// python3-rosbag (tests/bag/fixtures/write_ros1_bag.py): the bag must map like
// the files it was made from, with the bag's stamps in the trajectory.

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <sstream>
#include <vector>

#include <nlohmann/json.hpp>

#include "apps/cli_test_util.hpp"
#include "rescuemap/io/trajectory_io.hpp"

namespace rescuemap {
namespace {

namespace fs = std::filesystem;
using testing::CliTempDir;
using testing::run_rescuemap;

const fs::path kWriter = fs::path(RESCUEMAP_SOURCE_DIR) / "tests/bag/fixtures/write_ros1_bag.py";

int python_writer(const std::string& args) {
  return std::system(("/usr/bin/python3 '" + kWriter.string() + "' " + args + " >/dev/null 2>&1").c_str());
}

double max_pose_diff(const Trajectory& a, const Trajectory& b) {
  double m = 0;
  for (std::size_t k = 0; k < a.size(); ++k)
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 4; ++c) m = std::max(m, std::abs(a.poses[k].matrix()(r, c) - b.poses[k].matrix()(r, c)));
  return m;
}

// One simulated run of 3 stops (about 2 s), shared by the tests below.
class BagCommand : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new CliTempDir("bagcmd");
    const auto r = run_rescuemap(*dir_, "simulate --out '" + (*dir_ / "sim").string() + "' --stops 3 --ply --threads 2");
    ASSERT_EQ(r.code, 0) << r.err;
    // The PLY scans alone (the .3d files would win in a directory with both).
    fs::create_directories(*dir_ / "ply");
    for (int k = 0; k < 3; ++k) {
      const std::string n = "scan00" + std::to_string(k) + ".ply";
      fs::copy_file(*dir_ / "sim" / n, *dir_ / "ply" / n);
    }
    // The odometry on a robot-like clock (1000 s on): `map DIR --poses` would match the
    // simulator's stamp 1 to scan 1 by number, and the bag's /tf_static is stamped 1000.
    Trajectory odo = read_trajectory(*dir_ / "sim/odometry.tum");
    for (double& t : odo.stamps) t += 1000.0;
    write_tum(*dir_ / "ply/odometry.tum", odo);
  }
  static void TearDownTestSuite() {
    delete dir_;
    dir_ = nullptr;
  }
  static CliTempDir* dir_;
};
CliTempDir* BagCommand::dir_ = nullptr;

TEST_F(BagCommand, SpinningStyleBagMapsLikeTheFilesWithRealStamps) {
  const CliTempDir& d = *dir_;
  ASSERT_EQ(python_writer("sim '" + (d / "ply").string() + "' '" + (d / "sim.bag").string() + "' --compression lz4"), 0)
      << "needs python3-rosbag (scripts/install-deps.sh --test)";
  auto files = run_rescuemap(d, "map '" + (d / "ply").string() + "' --poses '" + (d / "ply/odometry.tum").string() +
                                    "' --strategy metascan --trajectory '" + (d / "files.tum").string() + "' --quiet");
  ASSERT_EQ(files.code, 0) << files.err;
  auto bag = run_rescuemap(d, "map '" + (d / "sim.bag").string() + "' --strategy metascan --trajectory '" +
                                  (d / "bag.tum").string() + "' --report '" + (d / "bag.json").string() + "' --quiet");
  ASSERT_EQ(bag.code, 0) << bag.err;
  const Trajectory a = read_trajectory(d / "files.tum"), b = read_trajectory(d / "bag.tum");
  ASSERT_EQ(a.size(), 3u);
  ASSERT_EQ(b.size(), 3u);
  // Same floats, same pose guesses (the identity mount composes exactly): the same map.
  EXPECT_EQ(max_pose_diff(a, b), 0.0);
  for (std::size_t k = 0; k < 3; ++k) EXPECT_NEAR(a.stamps[k], b.stamps[k], 1e-9);  // the sim's clock, via ns
  EXPECT_GT(b.stamps[2], 10.0);  // real times, not scan numbers
  const auto rep = nlohmann::json::parse(testing::slurp(d / "bag.json"));
  EXPECT_EQ(rep["input_kind"], "bag-pointcloud2");
  EXPECT_EQ(rep["bag"]["sensor_frame"], "lidar");
  EXPECT_EQ(rep["bag"]["base_frame"], "base_link");
  EXPECT_EQ(rep["bag"]["odom_frame"], "odom");
  EXPECT_EQ(rep["bag"]["pose_source"], "odometry /odom");

  // info lists the topics; convert writes scans + poses that map the same way again.
  auto info = run_rescuemap(d, "info '" + (d / "sim.bag").string() + "' --json");
  ASSERT_EQ(info.code, 0) << info.err;
  const auto j = nlohmann::json::parse(info.out);
  EXPECT_EQ(j["format"], "ros1");
  ASSERT_EQ(j["topics"].size(), 4u);
  EXPECT_EQ(j["topics"][1]["topic"], "/points");
  EXPECT_EQ(j["topics"][1]["count"], 3);
  EXPECT_NEAR(j["duration_s"].get<double>(), a.stamps[2] - 1000.0, 1e-6);  // /tf_static at 1000 s
  auto conv = run_rescuemap(d, "convert '" + (d / "sim.bag").string() + "' '" + (d / "conv").string() + "' --scan-ext .ply");
  ASSERT_EQ(conv.code, 0) << conv.err;
  EXPECT_EQ(testing::slurp(d / "conv/scan001.ply").size(), testing::slurp(d / "ply/scan001.ply").size());
  const Trajectory c = read_trajectory(d / "conv/poses.tum");
  ASSERT_EQ(c.size(), 3u);
  EXPECT_NEAR(c.stamps[1], a.stamps[1], 1e-6);
}

TEST_F(BagCommand, NoddingScannerBagMapsLikeTheRawLog) {
  const CliTempDir& d = *dir_;
  ASSERT_EQ(python_writer("rawlog '" + (d / "sim/raw.rmlog").string() + "' '" + (d / "nod.bag").string() + "' --compression bz2"), 0);
  // The reader is under test, not the defaults: fixed ICP settings. With the adaptive defaults
  // (derived voxel, 3-sigma distance, 150 iterations) this 3-stop run's ICP ends at the iteration
  // cap, and the float32 LaserScan angles' 1e-7 differences grow to 0.3-4 mm (docs/mapping.md).
  const std::string fixed = " --max-dist 0.25 --max-iter 50 --set adaptive.voxel=false";
  auto raw = run_rescuemap(d, "map '" + (d / "sim/raw.rmlog").string() + "' --strategy metascan --trajectory '" +
                                  (d / "raw.tum").string() + "' --quiet" + fixed);
  ASSERT_EQ(raw.code, 0) << raw.err;
  auto bag = run_rescuemap(d, "map '" + (d / "nod.bag").string() + "' --scan-topic /scan --tilt-joint tilt_joint "
                                  "--tilt-latency 0.01 --strategy metascan --trajectory '" + (d / "nod.tum").string() +
                                  "' --report '" + (d / "nod.json").string() + "' --quiet" + fixed);
  ASSERT_EQ(bag.code, 0) << bag.err;
  const Trajectory a = read_trajectory(d / "raw.tum"), b = read_trajectory(d / "nod.tum");
  ASSERT_EQ(a.size(), 3u);
  ASSERT_EQ(b.size(), 3u);
  // LaserScan carries float32 angles and the stamps go through ns: the same map to well under a millimetre.
  EXPECT_LT(max_pose_diff(a, b), 1e-4);
  EXPECT_NEAR(b.stamps[0], 1000.0 + a.stamps[0], 1e-6);  // the bag's clock starts at 1000 s
  const auto rep = nlohmann::json::parse(testing::slurp(d / "nod.json"));
  EXPECT_EQ(rep["input_kind"], "bag-nodding");
  EXPECT_EQ(rep["bag"]["sensor_frame"], "laser");
}

TEST(BagCommandServe, ServesAnMcapBag) {
  const CliTempDir d("bagserve");
  const std::string mcap = (fs::path(RESCUEMAP_SOURCE_DIR) / "tests/bag/fixtures/synthetic_zstd_le.mcap").string();
  auto r = run_rescuemap(d, "serve --input '" + mcap + "' --strategy odometry --pace max --port 0 --exit-when-done "
                             "--map-out '" + (d / "out").string() + "'");
  ASSERT_EQ(r.code, 0) << r.out << r.err;
  EXPECT_NE(r.out.find("bag "), std::string::npos) << r.out;
  const Trajectory t = read_trajectory(d / "out/trajectory.tum");
  ASSERT_EQ(t.size(), 3u);
  // Odometry strategy: the poses are the bag's guesses.
  EXPECT_NEAR(t.poses[1].translation().x(), 0.2 * 0.55 + 0.1 * std::cos(0.1 * 0.55), 1e-6);
  // The stamps are the bag's clock, as `map --trajectory` writes them (not the scan numbers).
  r = run_rescuemap(d, "map '" + mcap + "' --strategy odometry --quiet --trajectory '" + (d / "map.tum").string() + "'");
  ASSERT_EQ(r.code, 0) << r.err;
  const Trajectory m = read_trajectory(d / "map.tum");
  ASSERT_EQ(m.size(), 3u);
  for (std::size_t i = 0; i < 3; ++i) EXPECT_DOUBLE_EQ(t.stamps[i], m.stamps[i]) << i;
  EXPECT_NE(t.stamps[1], 1.0);
}

// --pace N on a bag replays it at N times its own clock (the timing itself is
// checked on a manual clock in tests/server/test_pipeline.cpp, PacesARecordingByItsStamps).
TEST(BagCommandServe, PacesABagByItsOwnClock) {
  const CliTempDir d("bagpace");
  const std::string mcap = (fs::path(RESCUEMAP_SOURCE_DIR) / "tests/bag/fixtures/synthetic_zstd_le.mcap").string();
  auto r = run_rescuemap(d, "serve --input '" + mcap + "' --strategy odometry --pace 1000 --port 0 --exit-when-done "
                             "--map-out '" + (d / "out").string() + "'");
  ASSERT_EQ(r.code, 0) << r.out << r.err;
  EXPECT_NE(r.out.find("pace the bag's clock x 1000"), std::string::npos) << r.out;
  EXPECT_EQ(read_trajectory(d / "out/trajectory.tum").size(), 3u);
  r = run_rescuemap(d, "serve --input '" + mcap + "' --strategy odometry --port 0 --exit-when-done");
  ASSERT_EQ(r.code, 0) << r.out << r.err;
  EXPECT_NE(r.out.find("pace max"), std::string::npos) << r.out;  // no --pace: as fast as possible
}

// `simulate --bag` (io/bag/bag_writer.hpp) read by readers we did not write:
// python3-rosbag for the ROS 1 bag, @mcap/core + @foxglove/cdr for the MCAP
// (tests/bag/fixtures/read_mcap.mjs); the rosbag2 directory by sqlite3 through our
// reader. Each bag must map like the raw log the same run wrote.
TEST(BagCommandSimulate, SimulateWritesBagsThatMapLikeTheRawLog) {
  const CliTempDir d("simbag");
  const std::vector<std::string> bags = {"run.bag", "run.mcap", "run_db3"};
  for (const std::string& b : bags) {
    // Same seed, same run: each call rewrites the same raw.rmlog.
    auto r = run_rescuemap(d, "simulate --out '" + (d / "sim").string() + "' --stops 3 --threads 2 --bag '" +
                                  (d / b).string() + "'");
    ASSERT_EQ(r.code, 0) << r.err;
    EXPECT_NE(r.out.find("wrote " + (d / b).string()), std::string::npos) << r.out;
  }
  EXPECT_TRUE(fs::exists(d / "run_db3/metadata.yaml"));
  EXPECT_TRUE(fs::exists(d / "run_db3/run_db3_0.db3"));

  // python3-rosbag: the indexed ROS 1 reader deserialises every message with the
  // definitions from our connection headers.
  testing::write_text(d / "read.py",
                      "import json, sys, rosbag\n"
                      "b = rosbag.Bag(sys.argv[1])\n"
                      "n = {}; scan = None; joint = None; odom = None\n"
                      "for topic, m, t in b.read_messages():\n"
                      "    n[topic] = n.get(topic, 0) + 1\n"
                      "    if topic == '/scan' and scan is None:\n"
                      "        scan = [m.header.frame_id, len(m.ranges), m.header.stamp.to_sec(), t.to_sec()]\n"
                      "    if topic == '/joint_states' and joint is None: joint = [list(m.name), list(m.position)]\n"
                      "    if topic == '/odom' and odom is None: odom = [m.header.frame_id, m.child_frame_id]\n"
                      "print(json.dumps({'counts': n, 'types': {k: v.msg_type for k, v in "
                      "b.get_type_and_topic_info().topics.items()}, 'scan': scan, 'joint': joint, 'odom': odom}))\n");
  ASSERT_EQ(std::system(("/usr/bin/python3 '" + (d / "read.py").string() + "' '" + (d / "run.bag").string() +
                         "' > '" + (d / "py.json").string() + "'")
                            .c_str()),
            0)
      << "needs python3-rosbag (scripts/install-deps.sh --test)";
  const auto py = nlohmann::json::parse(testing::slurp(d / "py.json"));
  EXPECT_EQ(py["types"]["/scan"], "sensor_msgs/LaserScan");
  EXPECT_EQ(py["types"]["/joint_states"], "sensor_msgs/JointState");
  EXPECT_EQ(py["types"]["/odom"], "nav_msgs/Odometry");
  EXPECT_EQ(py["counts"]["/odom"], 3);
  EXPECT_GT(py["counts"]["/scan"].get<int>(), 100);
  EXPECT_EQ(py["scan"][0], "laser");
  EXPECT_GT(py["scan"][1].get<int>(), 100);
  EXPECT_NEAR(py["scan"][2].get<double>(), py["scan"][3].get<double>(), 1e-9);  // header stamp = record time
  EXPECT_EQ(py["joint"][0][0], "tilt_joint");
  EXPECT_EQ(py["odom"][0], "odom");
  EXPECT_EQ(py["odom"][1], "base_link");

  // @mcap/core (CRCs validated where present) + @foxglove/cdr.
  const fs::path reader = fs::path(RESCUEMAP_SOURCE_DIR) / "tests/bag/fixtures/read_mcap.mjs";
  ASSERT_EQ(std::system(("node '" + reader.string() + "' '" + (d / "run.mcap").string() + "' > '" +
                         (d / "mcap.json").string() + "'")
                            .c_str()),
            0)
      << "needs node and the npm packages of tests/bag/fixtures (scripts/install-deps.sh --test)";
  const auto mc = nlohmann::json::parse(testing::slurp(d / "mcap.json"));
  EXPECT_TRUE(mc["footer"].get<bool>());
  EXPECT_EQ(mc["topics"]["/scan"]["type"], "sensor_msgs/msg/LaserScan");
  EXPECT_EQ(mc["topics"]["/scan"]["encoding"], "cdr");
  EXPECT_EQ(mc["topics"]["/scan"]["count"], py["counts"]["/scan"]);
  EXPECT_EQ(mc["topics"]["/joint_states"]["count"], py["counts"]["/joint_states"]);
  EXPECT_EQ(mc["topics"]["/odom"]["count"], 3);
  EXPECT_EQ(mc["scan"]["frame_id"], "laser");
  EXPECT_EQ(mc["scan"]["n"], py["scan"][1]);
  EXPECT_NEAR(mc["scan"]["stamp"].get<double>(), py["scan"][2].get<double>(), 1e-6);
  EXPECT_EQ(mc["joint"]["names"][0], "tilt_joint");

  // Fixed ICP settings, as in NoddingScannerBagMapsLikeTheRawLog: the writers and readers are under
  // test, and with the adaptive defaults this 3-stop run's ICP ends at its iteration cap.
  const std::string fixed = " --max-dist 0.25 --max-iter 50 --set adaptive.voxel=false";
  auto raw = run_rescuemap(d, "map '" + (d / "sim/raw.rmlog").string() + "' --strategy metascan --trajectory '" +
                                  (d / "raw.tum").string() + "' --quiet" + fixed);
  ASSERT_EQ(raw.code, 0) << raw.err;
  const Trajectory a = read_trajectory(d / "raw.tum");
  ASSERT_EQ(a.size(), 3u);
  for (const std::string& b : bags) {
    const fs::path tum = d / (b + ".tum");
    auto r = run_rescuemap(d, "map '" + (d / b).string() + "' --tilt-latency 0.01 --strategy metascan --trajectory '" +
                                  tum.string() + "' --quiet" + fixed);
    ASSERT_EQ(r.code, 0) << b << ": " << r.err;
    const Trajectory t = read_trajectory(tum);
    ASSERT_EQ(t.size(), 3u) << b;
    // float32 LaserScan angles and ns stamps: the same map to well under a millimetre.
    EXPECT_LT(max_pose_diff(a, t), 1e-4) << b;
    EXPECT_NEAR(t.stamps[0], 1000.0 + a.stamps[0], 1e-6) << b;  // the bag's clock: the simulator's + 1000 s
  }
}

TEST(BagCommandErrors, BadBagsExitTwoNamingFileAndPlace) {
  const CliTempDir d("bagerr");
  ASSERT_EQ(python_writer("synthetic '" + (d / "syn.bag").string() + "' --compression lz4 --chunk-threshold 3000"), 0);
  const std::string bytes = testing::slurp(d / "syn.bag");
  testing::write_text(d / "cut.bag", bytes.substr(0, bytes.size() / 2));
  auto r = run_rescuemap(d, "map '" + (d / "cut.bag").string() + "' --quiet");
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("cut.bag"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("byte"), std::string::npos) << r.err;
  r = run_rescuemap(d, "info '" + (d / "cut.bag").string() + "'");
  EXPECT_EQ(r.code, 2);
  r = run_rescuemap(d, "map '" + (d / "syn.bag").string() + "' --cloud-topic /nope --quiet");
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("has no topic /nope"), std::string::npos) << r.err;
  r = run_rescuemap(d, "map '" + (d / "syn.bag").string() + "' --scan-topic /points --quiet");
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("sensor_msgs/LaserScan"), std::string::npos) << r.err;
  // info on the committed MCAP fixture (written by @mcap/core).
  r = run_rescuemap(d, "info '" + (fs::path(RESCUEMAP_SOURCE_DIR) / "tests/bag/fixtures/synthetic_zstd_le.mcap").string() + "'");
  EXPECT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.out.find("mcap"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("sensor_msgs/PointCloud2"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("duration 1.000 s"), std::string::npos) << r.out;
  // Pose guesses from a tf chain that does not exist.
  r = run_rescuemap(d, "map '" + (d / "syn.bag").string() + "' --odom-frame map --base-frame base_link --quiet");
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("topic /points, message"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("no path between map and base_link"), std::string::npos) << r.err;
}

}  // namespace
}  // namespace rescuemap
