#pragma once
// Decoding the ROS messages rescuemap maps from, from either serialisation:
//  - ROS 1 (wiki.ros.org/roscpp/Overview/MessagesSerializationAndAdaptingTypes):
//    little-endian, packed, strings and variable arrays as u32 length + elements;
//  - CDR as ROS 2 writes it (OMG CDR, XCDR1): a 4-byte encapsulation header
//    (byte 1: 0 big-endian, 1 little-endian), then every primitive aligned to its
//    own size counted from the end of that header, strings as u32 length
//    including the terminating NUL.
// The std_msgs/Header differs (ROS 1 has a u32 seq first). A message that does
// not end where its fields end, or ends early, is malformed: ParseError naming
// the message (describe_message) and the byte inside it.

#include <cstdint>
#include <string>
#include <vector>

#include <Eigen/Geometry>

#include "rescuemap/core/point_cloud.hpp"
#include "rescuemap/core/transform.hpp"
#include "rescuemap/io/bag/bag_reader.hpp"

namespace rescuemap {

struct RosHeader {
  std::int64_t stamp_ns = 0;
  std::string frame_id;
};

struct PointCloud2Params {
  bool drop_non_finite = true;  // NaN/inf points (organised clouds' "no return") are dropped
  bool keep_intensity = true;   // fill cloud.intensity from an "intensity" field when there is one
  // Fill time_s from a per-point time field (time, t, timestamp or offset_time, the
  // first present): relative to header.stamp, in s for float32/float64 fields and
  // in ns for integer ones (Ouster's t, Livox's offset_time).
  bool keep_time = false;
};

struct DecodedPointCloud2 {
  RosHeader header;
  PointCloud cloud;           // in header.frame_id, metres
  std::size_t width = 0, height = 0;
  std::size_t dropped = 0;    // non-finite points dropped
  std::size_t payload_bytes = 0;  // the data[] array's size
  bool xyz_double = false;    // x/y/z were float64
  std::vector<double> time_s; // keep_time: per kept point, s after header.stamp; empty without a time field
  std::string time_field;     // the time field's name ("" = none)
};

struct DecodedOdometry {
  RosHeader header;  // header.frame_id: the odometry frame
  std::string child_frame_id;
  Transform T_frame_child = Transform::Identity();
};

struct DecodedTransform {
  RosHeader header;  // parent frame
  std::string child_frame_id;
  Transform T_parent_child = Transform::Identity();
};

struct DecodedLaserScan {
  RosHeader header;
  float angle_min = 0, angle_max = 0, angle_increment = 0, time_increment = 0, scan_time = 0, range_min = 0,
        range_max = 0;
  std::vector<float> ranges;
};

struct DecodedJointState {
  RosHeader header;
  std::vector<std::string> name;
  std::vector<double> position;
};

struct DecodedImu {
  RosHeader header;
  Eigen::Quaterniond orientation = Eigen::Quaterniond::Identity();  // of header.frame_id in a world frame
};

// The type names each decoder accepts (after BagConnection's normalisation).
inline constexpr const char* kPointCloud2Type = "sensor_msgs/PointCloud2";
inline constexpr const char* kOdometryType = "nav_msgs/Odometry";
inline constexpr const char* kTfMessageType = "tf2_msgs/TFMessage";
inline constexpr const char* kLaserScanType = "sensor_msgs/LaserScan";
inline constexpr const char* kJointStateType = "sensor_msgs/JointState";
inline constexpr const char* kImuType = "sensor_msgs/Imu";

// `where` names the message in errors (describe_message()). Throw ParseError for a
// connection of the wrong type or encoding and for malformed data.
DecodedPointCloud2 decode_point_cloud2(const BagMessageView& m, const std::string& where,
                                       const PointCloud2Params& params = {});
DecodedOdometry decode_odometry(const BagMessageView& m, const std::string& where);
std::vector<DecodedTransform> decode_tf_message(const BagMessageView& m, const std::string& where);
DecodedLaserScan decode_laser_scan(const BagMessageView& m, const std::string& where);
DecodedJointState decode_joint_state(const BagMessageView& m, const std::string& where);
// An Imu without an orientation estimate (orientation_covariance[0] = -1, REP 145)
// is an error: the only thing read from it is the orientation.
DecodedImu decode_imu(const BagMessageView& m, const std::string& where);

// ROS 1 md5sums of the types above (genmsg), checked against a ROS 1 connection's
// md5sum so that a different definition under the same name is refused; empty for unknown types.
std::string ros1_md5sum(const std::string& type);

}  // namespace rescuemap
