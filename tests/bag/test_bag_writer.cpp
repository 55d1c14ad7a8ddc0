// The bag writers (io/bag/bag_writer.hpp): every message encoder decodes back to
// what was written in both serialisations, and a nodding-scanner recording
// written in each format reads back through open_bag + read_bag_scans into the
// same 3D scans as the raw stops assembled directly. The independent readers
// (python3-rosbag, @mcap/core) check the files in tests/apps/test_bag_command.cpp.

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>

#include <Eigen/Geometry>

#include "common/temp_dir.hpp"
#include "rescuemap/core/error.hpp"
#include "rescuemap/io/bag/bag_reader.hpp"
#include "rescuemap/io/bag/bag_scan_source.hpp"
#include "rescuemap/io/bag/bag_writer.hpp"
#include "rescuemap/io/bag/ros_messages.hpp"
#include "rescuemap/sensor/raw_stop.hpp"

namespace rescuemap {
namespace {

namespace fs = std::filesystem;
using testing::TempDir;

BagMessageView view_of(const BagConnection& c, const std::vector<std::uint8_t>& bytes) {
  BagMessageView m;
  m.connection = &c;
  m.data = bytes;
  return m;
}

class BagWriterEncoding : public ::testing::TestWithParam<MessageEncoding> {};

TEST_P(BagWriterEncoding, MessagesDecodeToWhatWasWritten) {
  const MessageEncoding e = GetParam();
  BagConnection c;
  c.encoding = e;
  DecodedLaserScan ls;
  ls.header = RosHeader{1'234'567'890'123'456'789ll, "laser"};
  ls.angle_min = -2.0f;
  ls.angle_increment = 0.01f;
  ls.angle_max = -2.0f + 0.01f * 2;
  ls.time_increment = 1e-4f;
  ls.range_min = 0.02f;
  ls.range_max = 30.0f;
  ls.ranges = {1.5f, 0.0f, 29.25f};
  c.type = kLaserScanType;
  const DecodedLaserScan ls2 = decode_laser_scan(view_of(c, encode_laser_scan(ls, e)), "scan");
  EXPECT_EQ(ls2.header.stamp_ns, ls.header.stamp_ns);
  EXPECT_EQ(ls2.header.frame_id, "laser");
  EXPECT_EQ(ls2.angle_min, ls.angle_min);
  EXPECT_EQ(ls2.angle_increment, ls.angle_increment);
  EXPECT_EQ(ls2.time_increment, ls.time_increment);
  EXPECT_EQ(ls2.range_max, ls.range_max);
  EXPECT_EQ(ls2.ranges, ls.ranges);

  DecodedJointState js;
  js.header = RosHeader{5'000'000'001ll, ""};
  js.name = {"pan", "tilt_joint"};
  js.position = {0.25, -0.7853981633974483};
  c.type = kJointStateType;
  const DecodedJointState js2 = decode_joint_state(view_of(c, encode_joint_state(js, e)), "joint");
  EXPECT_EQ(js2.header.stamp_ns, js.header.stamp_ns);
  EXPECT_EQ(js2.name, js.name);
  EXPECT_EQ(js2.position, js.position);  // float64: exact

  DecodedOdometry od;
  od.header = RosHeader{7'500'000'000ll, "odom"};
  od.child_frame_id = "base_link";
  od.T_frame_child = Transform::Identity();
  od.T_frame_child.linear() = (Eigen::AngleAxisd(0.3, Eigen::Vector3d::UnitZ()) *
                               Eigen::AngleAxisd(-0.05, Eigen::Vector3d::UnitY()) *
                               Eigen::AngleAxisd(0.02, Eigen::Vector3d::UnitX()))
                                  .toRotationMatrix();
  od.T_frame_child.translation() = Eigen::Vector3d(1.25, -3.5, 0.0);
  c.type = kOdometryType;
  const DecodedOdometry od2 = decode_odometry(view_of(c, encode_odometry(od, e)), "odom");
  EXPECT_EQ(od2.header.frame_id, "odom");
  EXPECT_EQ(od2.child_frame_id, "base_link");
  EXPECT_LT((od2.T_frame_child.matrix() - od.T_frame_child.matrix()).cwiseAbs().maxCoeff(), 1e-12);
}

INSTANTIATE_TEST_SUITE_P(BothSerialisations, BagWriterEncoding,
                         ::testing::Values(MessageEncoding::kRos1, MessageEncoding::kCdr),
                         [](const ::testing::TestParamInfo<MessageEncoding>& i) {
                           return std::string(i.param == MessageEncoding::kRos1 ? "ros1" : "cdr");
                         });

TEST(BagWriter, FormatIsChosenByThePath) {
  EXPECT_EQ(bag_write_format_for("a/run.bag"), BagWriteFormat::kRos1);
  EXPECT_EQ(bag_write_format_for("run.mcap"), BagWriteFormat::kMcap);
  EXPECT_EQ(bag_write_format_for("run.db3"), BagWriteFormat::kRos2Sqlite);
  EXPECT_EQ(bag_write_format_for("out/run"), BagWriteFormat::kRos2Sqlite);
  EXPECT_THROW(bag_write_format_for("run.ply"), InvalidArgument);
}

// A stop-and-go nodding scanner facing a wall 3 m ahead: 2D scans across a
// -40..+40 degree sweep with the tilt read at 50 Hz (the raw stop the simulator records).
std::vector<RawStop> nodding_stops() {
  std::vector<RawStop> stops;
  for (int k = 0; k < 2; ++k) {
    RawStop s;
    s.index = k;
    s.stamp = 10.0 * k;
    s.odometry = Odometry2D{0.5 * k, 0.1 * k, 0.2 * k};
    s.imu = ImuAttitude{0.01, -0.02 * k};
    s.geometry.angle_min = -1.0;
    s.geometry.angle_increment = 0.01;
    s.geometry.time_increment = 1e-4;
    s.geometry.range_min = 0.02;
    s.geometry.range_max = 30.0;
    s.geometry.num_beams = 201;
    for (int i = 0; i <= 100; ++i) s.tilt.push_back({s.stamp + 0.02 * i, (-40.0 + 0.8 * i) * M_PI / 180.0});
    for (int j = 0; j < 80; ++j) {
      Scan2D sc;
      sc.stamp = s.stamp + 0.01 + 0.025 * j;
      for (std::size_t b = 0; b < 201; ++b) sc.ranges.push_back(3.0f / static_cast<float>(std::cos(-1.0 + 0.01 * b)));
      s.scans.push_back(std::move(sc));
    }
    stops.push_back(std::move(s));
  }
  return stops;
}

class BagWriterFormat : public ::testing::TestWithParam<const char*> {};

TEST_P(BagWriterFormat, NoddingRecordingReadsBackAsTheAssembledStops) {
  const TempDir tmp("bagwriter");
  const fs::path path = tmp / GetParam();
  const std::vector<RawStop> stops = nodding_stops();
  const BagWriteResult w = write_nodding_bag(path, stops);
  EXPECT_EQ(w.messages, 2u * (1 + 101 + 80));
  auto bag = open_bag(path);
  const BagSummary s = bag->summarize();
  ASSERT_EQ(s.topics.size(), 3u);
  EXPECT_EQ(s.topics[0].topic, "/joint_states");
  EXPECT_EQ(s.topics[0].count, 202u);
  EXPECT_EQ(s.topics[1].topic, "/odom");
  EXPECT_EQ(s.topics[2].type, "sensor_msgs/LaserScan");
  EXPECT_EQ(s.topics[2].count, 160u);
  BagScanSourceParams p;
  p.scan_topic = "/scan";
  p.tilt_joint = "tilt_joint";
  p.assembly.actuator_latency_s = 0.0;
  const BagScanSet set = read_bag_scans(*bag, p);
  ASSERT_EQ(set.scans.size(), 2u);
  for (std::size_t k = 0; k < 2; ++k) {
    const BagScan& b = set.scans[k];
    EXPECT_NEAR(b.stamp, 1000.0 + stops[k].scans.front().stamp, 1e-9);
    EXPECT_LT((b.T_odom_scan.matrix() - T_odom_robot(stops[k]).matrix()).cwiseAbs().maxCoeff(), 1e-9);
    RawStop direct = stops[k];
    direct.mount = p.mount;
    direct.actuator_latency_s = 0.0;
    const PointCloud a = assemble_stop(direct).cloud;
    ASSERT_EQ(b.cloud.size(), a.size());
    float worst = 0;
    for (std::size_t i = 0; i < a.size(); ++i) worst = std::max(worst, (b.cloud.points[i] - a.points[i]).norm());
    EXPECT_LT(worst, 1e-4f);  // float32 angles and ns stamps in the bag
  }
}

INSTANTIATE_TEST_SUITE_P(EachFormat, BagWriterFormat, ::testing::Values("nod.bag", "nod.mcap", "nod.db3", "nod_dir"));

// --tilt-frame: the tilt from the tilt link's /tf (T_robot_tilt · Ry(θ)) gives the
// same 3D scans as the JointState of the same readings.
TEST(BagWriter, TiltFromTheTfOfTheTiltLinkGivesTheJointStateScans) {
  const TempDir tmp("bagtilttf");
  const std::vector<RawStop> stops = nodding_stops();
  write_nodding_bag(tmp / "joint.mcap", stops);
  NoddingBagParams wp;
  wp.tilt_as_tf = true;
  write_nodding_bag(tmp / "tf.bag", stops, wp);
  BagScanSourceParams p;
  p.scan_topic = "/scan";
  auto a_bag = open_bag(tmp / "joint.mcap");
  const BagScanSet a = read_bag_scans(*a_bag, p);
  p.tilt_frame = "tilt_link";
  auto b_bag = open_bag(tmp / "tf.bag");
  const BagScanSet b = read_bag_scans(*b_bag, p);
  ASSERT_EQ(a.scans.size(), 2u);
  ASSERT_EQ(b.scans.size(), 2u);
  for (std::size_t k = 0; k < 2; ++k) {
    ASSERT_EQ(a.scans[k].cloud.size(), b.scans[k].cloud.size());
    float worst = 0;
    for (std::size_t i = 0; i < a.scans[k].cloud.size(); ++i)
      worst = std::max(worst, (a.scans[k].cloud.points[i] - b.scans[k].cloud.points[i]).norm());
    EXPECT_LT(worst, 1e-6f);  // the angle through a quaternion and back: round-off only
    EXPECT_EQ(a.scans[k].stamp, b.scans[k].stamp);
  }
  // A tilt link that is not rotated about the mount's tilt axis is refused, not misread.
  std::vector<RawStop> rolled = stops;
  for (RawStop& s : rolled) s.mount.tilt_in_robot.roll = 0.1;
  write_nodding_bag(tmp / "rolled.bag", rolled, wp);
  auto c_bag = open_bag(tmp / "rolled.bag");
  try {
    read_bag_scans(*c_bag, p);
    ADD_FAILURE() << "a tilt link off the tilt axis was accepted";
  } catch (const ParseError& e) {
    EXPECT_NE(std::string(e.what()).find("not a rotation about the mount's tilt axis"), std::string::npos) << e.what();
  }
  p.tilt_frame = "no_such_link";
  EXPECT_THROW(read_bag_scans(*b_bag, p), ParseError);
}

}  // namespace
}  // namespace rescuemap
