#pragma once
// Writing ROS bags, so that the simulator's runs can be played to ROS tools and
// to our own bag readers (issue 14, "the simulator can write them"):
//  - ROS 1 bag format 2.0 (wiki.ros.org/Bags/Format/2.0): uncompressed chunks
//    of about 768 KiB (rosbag's default threshold), each followed by its index
//    records, and the connection + chunk info records at the end, so indexed
//    readers (python3-rosbag, rosbag play) open it;
//  - rosbag2 sqlite3 storage: a .db3 (topics + messages tables, CDR
//    little-endian), or a bag directory with NAME_0.db3 and metadata.yaml;
//  - MCAP (mcap.dev/spec), profile ros2, CDR little-endian, messages unchunked
//    and uncompressed, no summary section (readers stream it front to back, as
//    ours does; an indexed reader rebuilds the index).
// The format is chosen by the path: .bag, .mcap, .db3, or a directory (no
// extension) for rosbag2. No compression is written.
//
// The message encoders are the inverse of io/bag/ros_messages.hpp's decoders,
// in either serialisation; Odometry is written with zero twist and covariance.

#include <cstdint>
#include <filesystem>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "rescuemap/io/bag/bag_reader.hpp"
#include "rescuemap/io/bag/ros_messages.hpp"
#include "rescuemap/sensor/raw_stop.hpp"

namespace rescuemap {

enum class BagWriteFormat { kRos1, kRos2Sqlite, kMcap };

// .bag -> ROS 1, .mcap -> MCAP, .db3 or no extension (a directory) -> rosbag2
// sqlite3; anything else is InvalidArgument.
BagWriteFormat bag_write_format_for(const std::filesystem::path& path);

std::vector<std::uint8_t> encode_laser_scan(const DecodedLaserScan& m, MessageEncoding e);
std::vector<std::uint8_t> encode_joint_state(const DecodedJointState& m, MessageEncoding e);
std::vector<std::uint8_t> encode_odometry(const DecodedOdometry& m, MessageEncoding e);
std::vector<std::uint8_t> encode_tf_message(const std::vector<DecodedTransform>& m, MessageEncoding e);

class BagWriter {
 public:
  // Creates the file (or directory); IoError when it cannot be written.
  static std::unique_ptr<BagWriter> open(const std::filesystem::path& path);
  virtual ~BagWriter() = default;
  // The serialisation write() expects (kRos1 for ROS 1 bags, kCdr otherwise).
  virtual MessageEncoding encoding() const = 0;
  // One of the types of ros_messages.hpp (kLaserScanType, ...) on `topic`; once per topic.
  virtual void add_topic(const std::string& topic, const std::string& type) = 0;
  // A serialised message, recorded at stamp_ns (ns since the epoch, >= 0).
  virtual void write(const std::string& topic, std::int64_t stamp_ns, std::span<const std::uint8_t> data) = 0;
  // Writes indexes / metadata and closes; the destructor closes too, but
  // swallows errors, so call it.
  virtual void close() = 0;
};

// The nodding scanner's raw recording (sim/robot_run.hpp's raw stops, or a raw
// log) as the topics a robot would publish:
//   scan_topic   sensor_msgs/LaserScan in frame laser_frame, one per 2D scan;
//   joint_topic  sensor_msgs/JointState, joint tilt_joint, one per tilt reading;
//   odom_topic   nav_msgs/Odometry odom_frame -> base_frame, one per stop at its
//                first 2D scan's stamp: x, y, yaw from the wheels, roll and pitch
//                from the IMU, z = 0 (T_odom_robot(), as the raw log's guess).
// With tilt_as_tf the tilt readings go to /tf instead, as robot_state_publisher
// would publish the tilt link: base_frame -> tilt_frame = T_robot_tilt · Ry(θ)
// (the stop's mount; sensor/mount.hpp), for readers that take the tilt from tf.
// The mount and the actuator latency are not in the bag otherwise: a reader
// takes them from its parameters (MountParams' defaults are the simulator's).
struct NoddingBagParams {
  std::string scan_topic = "/scan";
  std::string joint_topic = "/joint_states";
  std::string odom_topic = "/odom";
  std::string tilt_joint = "tilt_joint";
  std::string laser_frame = "laser";
  std::string odom_frame = "odom";
  std::string base_frame = "base_link";
  bool tilt_as_tf = false;
  std::string tilt_frame = "tilt_link";
  // Added to every stamp: the simulator's clock starts at 0, and ROS 1 time is
  // unsigned with 0 meaning "unset" to many tools. [0, 4e9]
  double clock_offset_s = 1000.0;
  void validate() const;
};

struct BagWriteResult {
  std::size_t messages = 0;
  std::vector<std::filesystem::path> files;  // what was written
};

BagWriteResult write_nodding_bag(const std::filesystem::path& path, std::span<const RawStop> stops,
                                 const NoddingBagParams& params = {});

}  // namespace rescuemap
