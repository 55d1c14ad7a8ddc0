// The three bag readers against writers we did not write (python3-rosbag,
// @mcap/core + @foxglove/cdr) and the test suite's own rosbag2 sqlite3 writer:
// the same recording must give the same scans and poses from each.

#include <gtest/gtest.h>

#include <fstream>

#include "bag/bag_test_util.hpp"
#include "rescuemap/core/error.hpp"
#include "rescuemap/io/bag/bag_reader.hpp"
#include "rescuemap/io/bag/ros_messages.hpp"
#include "rescuemap/sensor/pose6.hpp"

namespace rescuemap {
namespace {

using testing::TempDir;

std::vector<std::uint8_t> slurp(const std::filesystem::path& p) {
  std::ifstream in(p, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

void expect_synthetic_summary(BagReader& bag, BagFormat format) {
  const BagSummary s = bag.summarize();
  EXPECT_EQ(s.format, format);
  ASSERT_EQ(s.topics.size(), 4u);
  EXPECT_EQ(s.topics[0].topic, "/odom");
  EXPECT_EQ(s.topics[0].type, "nav_msgs/Odometry");
  EXPECT_EQ(s.topics[0].count, 21u);
  EXPECT_EQ(s.topics[1].topic, "/points");
  EXPECT_EQ(s.topics[1].type, "sensor_msgs/PointCloud2");
  EXPECT_EQ(s.topics[1].count, 3u);
  EXPECT_EQ(s.topics[3].topic, "/tf_static");
  EXPECT_NEAR(s.duration_s(), 1.0, 1e-9);
  EXPECT_EQ(s.start_ns, 1000000000000ll);
}

class Ros1Compression : public ::testing::TestWithParam<const char*> {};

TEST_P(Ros1Compression, PythonRosbagSyntheticGivesTheScansAndPoses) {
  TempDir dir("bag");
  // A small chunk threshold: several chunks, connections inside them.
  const auto path = testing::write_ros1_fixture(dir, std::string("synthetic --chunk-threshold 3000 --compression ") + GetParam(),
                                                "syn.bag");
  auto bag = open_bag(path);
  expect_synthetic_summary(*bag, BagFormat::kRos1);
  EXPECT_NE(bag->summarize().detail.find(GetParam()), std::string::npos);
  testing::expect_synthetic_scans(read_bag_scans(*bag, {}));
  // Pose guesses from /tf instead of /odom give the same poses.
  BagScanSourceParams p;
  p.odom_frame = "odom";
  p.base_frame = "base_link";
  const BagScanSet tf = read_bag_scans(*bag, p);
  EXPECT_EQ(tf.pose_source, "tf odom -> base_link");
  testing::expect_synthetic_scans(tf);
}
INSTANTIATE_TEST_SUITE_P(Bag, Ros1Compression, ::testing::Values("none", "bz2", "lz4"));

TEST(McapReader, FoxgloveWrittenZstdLittleEndian) {
  auto bag = open_bag(testing::fixtures_dir() / "synthetic_zstd_le.mcap");
  expect_synthetic_summary(*bag, BagFormat::kMcap);
  EXPECT_NE(bag->summarize().detail.find("zstd"), std::string::npos);
  testing::expect_synthetic_scans(read_bag_scans(*bag, {}));
}

TEST(McapReader, FoxgloveWrittenLz4BigEndianFloat64) {
  auto bag = open_bag(testing::fixtures_dir() / "synthetic_lz4_be_f64.mcap");
  expect_synthetic_summary(*bag, BagFormat::kMcap);
  testing::expect_synthetic_scans(read_bag_scans(*bag, {}), true);
}

TEST(SqliteReader, LittleAndBigEndianCdr) {
  TempDir dir("bag");
  for (auto kind : {testing::RosSerializer::Kind::kCdrLe, testing::RosSerializer::Kind::kCdrBe}) {
    const auto bagdir = testing::write_synthetic_db3(dir, kind, kind == testing::RosSerializer::Kind::kCdrLe ? "le" : "be");
    auto bag = open_bag(bagdir);
    expect_synthetic_summary(*bag, BagFormat::kRos2Sqlite);
    testing::expect_synthetic_scans(read_bag_scans(*bag, {}));
    // The .db3 file alone opens too.
    auto single = open_bag(bagdir / (bagdir.filename().string() + "_0.db3"));
    testing::expect_synthetic_scans(read_bag_scans(*single, {}));
  }
}

TEST(BagScanSource, StartEndWindowKeepsTheMiddleScan) {
  auto bag = open_bag(testing::fixtures_dir() / "synthetic_zstd_le.mcap");
  BagScanSourceParams p;
  p.start_s = 0.4;
  p.end_s = 0.6;
  const BagScanSet s = read_bag_scans(*bag, p);
  ASSERT_EQ(s.scans.size(), 1u);
  EXPECT_NEAR(s.scans[0].stamp, 1000.55, 1e-6);
}

// ---- bad input: ParseError naming the file and the place, never a crash ----

std::string error_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const ParseError& e) {
    return e.what();
  }
  return "(no ParseError)";
}

TEST(BagBadInput, TruncatedRos1BagAtEveryCutNamesAByteOffset) {
  TempDir dir("bag");
  const auto path = testing::write_ros1_fixture(dir, "synthetic --chunk-threshold 3000 --compression lz4", "syn.bag");
  const auto bytes = slurp(path);
  for (std::size_t cut = 0; cut < bytes.size(); cut += 97) {
    std::vector<std::uint8_t> b(bytes.begin(), bytes.begin() + static_cast<std::ptrdiff_t>(cut));
    const std::string e = error_of([&] {
      auto r = open_ros1_bag_bytes(b, "cut.bag");
      r->summarize();
    });
    // The index records at the end are not needed: a bag cut after its last chunk still reads.
    if (e == "(no ParseError)") continue;
    EXPECT_NE(e.find("cut.bag"), std::string::npos) << e;
    EXPECT_NE(e.find("byte"), std::string::npos) << e;
  }
}

TEST(BagBadInput, CorruptMcapChunkIsACrcOrDecompressionError) {
  auto bytes = slurp(testing::fixtures_dir() / "synthetic_zstd_le.mcap");
  int errors = 0;
  for (std::size_t pos = 40; pos < bytes.size(); pos += 211) {
    auto b = bytes;
    b[pos] ^= 0x5a;
    const std::string e = error_of([&] { open_mcap_bytes(b, "bad.mcap")->summarize(); });
    if (e != "(no ParseError)") {
      ++errors;
      EXPECT_NE(e.find("bad.mcap"), std::string::npos) << e;
    }
  }
  EXPECT_GT(errors, 10);
}

TEST(BagBadInput, WrongCrcIsNamed) {
  // The stored CRC of the first chunk, flipped: the chunk still decompresses but the CRC differs.
  auto bytes = slurp(testing::fixtures_dir() / "synthetic_zstd_le.mcap");
  // Find the first Chunk record (opcode 0x06) after the header record.
  std::size_t pos = 8;
  while (bytes[pos] != 0x06) {
    std::uint64_t len;
    std::memcpy(&len, &bytes[pos + 1], 8);
    pos += 9 + len;
  }
  bytes[pos + 9 + 24] ^= 1;  // start, end, uncompressed size (3 x u64), then the CRC
  const std::string e = error_of([&] { open_mcap_bytes(bytes, "crc.mcap")->summarize(); });
  EXPECT_NE(e.find("CRC"), std::string::npos) << e;
  EXPECT_NE(e.find("byte " + std::to_string(pos)), std::string::npos) << e;
}

TEST(BagBadInput, UnknownRos1CompressionAndMd5AreRefused) {
  TempDir dir("bag");
  const auto path = testing::write_ros1_fixture(dir, "synthetic --compression bz2", "syn.bag");
  auto bytes = slurp(path);
  const std::string s(bytes.begin(), bytes.end());
  auto c = s.find("compression=bz2");
  ASSERT_NE(c, std::string::npos);
  auto b = bytes;
  b[c + 13] = 'x';  // "bx2"
  EXPECT_NE(error_of([&] { open_ros1_bag_bytes(b, "c.bag")->summarize(); }).find("unknown chunk compression 'bx2'"),
            std::string::npos);
  // A different PointCloud2 definition (md5sum) on /points: decoding refuses it, naming the topic.
  const auto path2 = testing::write_ros1_fixture(dir, "synthetic --compression none", "plain.bag");
  auto plain = slurp(path2);
  std::string t(plain.begin(), plain.end());
  auto m = t.find("md5sum=1158d486");
  ASSERT_NE(m, std::string::npos);
  plain[m + 7] = '0';
  auto bag = open_ros1_bag_bytes(plain, "md5.bag");
  const std::string e = error_of([&] { read_bag_scans(*bag, {}); });
  EXPECT_NE(e.find("md5.bag: topic /points, message"), std::string::npos) << e;
  EXPECT_NE(e.find("differs from the standard one"), std::string::npos) << e;
}

TEST(BagBadInput, MissingTopicClockBackwardsAndNoTfPath) {
  TempDir dir("bag");
  const auto ok = testing::write_synthetic_db3(dir, testing::RosSerializer::Kind::kCdrLe, "ok");
  auto bag = open_bag(ok);
  BagScanSourceParams p;
  p.cloud_topic = "/velodyne_points";
  EXPECT_NE(error_of([&] { read_bag_scans(*bag, p); }).find("has no topic /velodyne_points"), std::string::npos);
  p = {};
  p.odom_topic = "/points";
  EXPECT_NE(error_of([&] { read_bag_scans(*bag, p); }).find("has type sensor_msgs/PointCloud2"), std::string::npos);

  const auto back = testing::write_synthetic_db3(dir, testing::RosSerializer::Kind::kCdrLe, "back", true, true);
  bag = open_bag(back);
  std::string e = error_of([&] { read_bag_scans(*bag, {}); });
  EXPECT_NE(e.find("topic /points, message"), std::string::npos) << e;
  EXPECT_NE(e.find("clock goes backwards"), std::string::npos) << e;
  EXPECT_NE(e.find("(row "), std::string::npos) << e;

  const auto notf = testing::write_synthetic_db3(dir, testing::RosSerializer::Kind::kCdrLe, "notf", false);
  bag = open_bag(notf);
  e = error_of([&] { read_bag_scans(*bag, {}); });
  EXPECT_NE(e.find("cloud frame velodyne is not linked to base_link"), std::string::npos) << e;
  EXPECT_NE(e.find("no path"), std::string::npos) << e;
}

TEST(BagBadInput, MalformedCdrMessageNamesTheByte) {
  // A PointCloud2 whose data[] claims more bytes than the message holds.
  BagConnection c;
  c.topic = "/points";
  c.type = kPointCloud2Type;
  c.encoding = MessageEncoding::kCdr;
  c.encoding_name = "cdr";
  testing::CloudSpec spec;
  spec.points = {{1, 2, 3}, {4, 5, 6}};
  std::string msg = testing::point_cloud2(testing::RosSerializer::Kind::kCdrLe, 5, "f", spec);
  BagMessageView m;
  m.connection = &c;
  std::vector<std::uint8_t> d(msg.begin(), msg.end());
  m.data = d;
  EXPECT_EQ(decode_point_cloud2(m, "w").cloud.size(), 2u);
  for (std::size_t cut = 0; cut + 1 < d.size(); ++cut) {
    m.data = std::span<const std::uint8_t>(d.data(), cut);
    const std::string e = error_of([&] { decode_point_cloud2(m, "x.db3: topic /points, message 3"); });
    EXPECT_NE(e.find("x.db3: topic /points, message 3"), std::string::npos) << cut << ": " << e;
  }
  // An extra trailing field: a different definition.
  d.insert(d.end(), {1, 2, 3, 4, 5, 6, 7, 8});
  m.data = d;
  EXPECT_NE(error_of([&] { decode_point_cloud2(m, "w"); }).find("does not match"), std::string::npos);
}

// --imu-topic: roll and pitch of the guesses from the Imu (slerped between its
// 100 Hz samples, which fall between the clouds' stamps), yaw and position from the
// flat odometry; the Imu's own yaw (1 rad, drifting) is not used.
TEST(BagImuPrior, RollAndPitchComeFromTheImuYawAndPositionFromOdometry) {
  const TempDir dir("bagimu");
  const auto path = testing::write_ros1_fixture(dir, "imu", "imu.bag");
  auto bag = open_bag(path);
  BagScanSourceParams p;
  const BagScanSet flat = read_bag_scans(*bag, p);
  p.imu_topic = "/imu";
  const BagScanSet set = read_bag_scans(*bag, p);
  ASSERT_EQ(set.scans.size(), 3u);
  EXPECT_NE(set.pose_source.find("Imu /imu"), std::string::npos) << set.pose_source;
  const Transform T_base_velodyne = testing::yaw_pose(0.1, 0, 0.5, M_PI / 2);
  for (int s = 0; s < 3; ++s) {
    const double t = testing::kSynCloudT[s];
    const Pose6 got = pose6_from_transform(set.scans[s].T_odom_scan * T_base_velodyne.inverse());
    EXPECT_NEAR(got.roll, 0.1 * std::sin(2 * t), 2e-5) << "scan " << s;
    EXPECT_NEAR(got.pitch, 0.05 + 0.04 * t, 2e-5) << "scan " << s;
    EXPECT_NEAR(got.yaw, 0.1 * t, 1e-9) << "scan " << s;
    EXPECT_NEAR(got.x, 0.2 * t, 1e-9);
    EXPECT_NEAR(got.y, 0.0, 1e-9);
    EXPECT_NEAR(got.z, 0.0, 1e-9);
    // Without the Imu the guess is the flat odometry.
    const Pose6 f = pose6_from_transform(flat.scans[s].T_odom_scan * T_base_velodyne.inverse());
    EXPECT_NEAR(f.roll, 0.0, 1e-9);
    EXPECT_NEAR(f.pitch, 0.0, 1e-9);
  }
  p.imu_topic = "/odom";  // not an Imu
  EXPECT_THROW(read_bag_scans(*bag, p), ParseError);
  p.imu_topic = "/no_imu";
  EXPECT_THROW(read_bag_scans(*bag, p), ParseError);
}

// --deskew: a wall measured by a spinning LiDAR moving at 2 m/s and turning at
// 1 rad/s over a 0.1 s revolution is straight (x = 5 m in odom) to < 1 cm after
// de-skewing by the per-point time (float32 s, then uint32 ns; measured 6e-7 m), and 10 cm off without.
TEST(BagDeskew, AWallIsStraightAfterDeskewingAndBentBefore) {
  const TempDir dir("bagskew");
  const auto path = testing::write_ros1_fixture(dir, "skew", "skew.bag");
  auto bag = open_bag(path);
  BagScanSourceParams p;
  auto wall_error = [&](const BagScanSet& set, std::size_t s) {
    double worst = 0;
    for (const Point3f& q : set.scans[s].cloud.points) {
      const Eigen::Vector3d w = set.scans[s].T_odom_scan * q.cast<double>();
      worst = std::max({worst, std::abs(w.x() - 5.0), std::abs(w.z() - 0.3)});
    }
    return worst;
  };
  const BagScanSet skewed = read_bag_scans(*bag, p);
  p.deskew = true;
  const BagScanSet fixed = read_bag_scans(*bag, p);
  ASSERT_EQ(skewed.scans.size(), 2u);
  ASSERT_EQ(fixed.scans.size(), 2u);
  for (std::size_t s = 0; s < 2; ++s) {
    ASSERT_EQ(fixed.scans[s].cloud.size(), 200u);
    EXPECT_GT(wall_error(skewed, s), 0.05) << "scan " << s;  // measured 0.105 m
    EXPECT_LT(wall_error(fixed, s), 0.01) << "scan " << s;
  }
  // A cloud without a time field cannot be de-skewed: an error, not the skewed cloud.
  const auto plain = testing::write_ros1_fixture(dir, "synthetic", "syn.bag");
  auto bag2 = open_bag(plain);
  EXPECT_THROW(read_bag_scans(*bag2, p), ParseError);
}

}  // namespace
}  // namespace rescuemap
