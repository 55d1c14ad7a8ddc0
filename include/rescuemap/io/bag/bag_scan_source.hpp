#pragma once
// The 3D scans of a bag with their odometry pose guesses, as the mapper takes
// them: either one sensor_msgs/PointCloud2 message per scan (stop-and-go or
// spinning scanners), or the nodding scanner's sensor_msgs/LaserScan stream
// plus the tilt joint's sensor_msgs/JointState (or the tilt link's /tf), assembled into one 3D scan per
// nod with sensor/assembly.hpp. Pose guesses come from nav_msgs/Odometry or
// from /tf (odom_frame -> base_frame), interpolated to each scan's stamp and
// chained through /tf and /tf_static to the scanner's frame.

#include <cstdint>
#include <string>
#include <vector>

#include "rescuemap/core/point_cloud.hpp"
#include "rescuemap/core/transform.hpp"
#include "rescuemap/io/bag/bag_reader.hpp"
#include "rescuemap/sensor/assembly.hpp"
#include "rescuemap/sensor/mount.hpp"

namespace rescuemap {

struct BagScanSourceParams {
  std::string cloud_topic;  // PointCloud2 topic; "" = the only one (unless scan_topic is set)
  std::string scan_topic;   // LaserScan topic of a nodding scanner
  std::string tilt_joint;   // JointState joint carrying the tilt angle (rad); "" = the only joint
  // The tilt link's frame: the tilt angle from the /tf transforms parent -> tilt_frame
  // instead of a JointState, taken as T_robot_tilt · Ry(θ) (sensor/mount.hpp; the
  // frame robot_state_publisher publishes for the tilt joint). "" = from JointState.
  std::string tilt_frame;
  std::string odom_topic;   // Odometry topic; "" = the only one, if any (unless odom_frame is set)
  std::string odom_frame;   // with base_frame: pose guesses from /tf instead of an Odometry topic
  std::string base_frame;   // robot frame; default: the Odometry's child_frame_id
  // sensor_msgs/Imu topic: the pose guess's roll and pitch from its orientation,
  // slerped to the scan's stamp; yaw and position stay the odometry's (an IMU
  // without a magnetometer drifts in yaw, and wheels do not see roll and pitch:
  // Robbie's guess, SYSTEM.md §2). The Imu's frame is taken as the base frame (no
  // mount rotation is applied). "" = off.
  std::string imu_topic;
  // PointCloud2 with a per-point time field (ros_messages.hpp, PointCloud2Params::
  // keep_time): move every point into the sensor frame at the cloud's stamp with
  // the odometry at the point's time (constant velocity between the bracketing
  // samples, the interpolation of the pose guesses), undoing the motion during a
  // spinning LiDAR's revolution. Needs odometry or tf poses and the time field.
  bool deskew = false;
  double start_s = -1.0;    // s after the bag's first message; scans before are skipped (-1 = open)
  double end_s = -1.0;      // s after the bag's first message; scans after are skipped (-1 = open)
  double max_pose_gap_s = 0.5;     // a scan further than this from any pose sample is an error
  // Nodding scanner: a nod is a monotonic run of the tilt angle spanning at least
  // min_nod_deg; readings further apart than max_tilt_gap_s end a run.
  double min_nod_deg = 10.0;
  double nod_hysteresis_deg = 1.0;  // a sweep turns only after coming back this far (reading noise)
  double max_tilt_gap_s = 0.5;
  std::size_t min_scans_per_nod = 10;
  MountParams mount;        // T_robot_tilt and T_tilt_scanner of the nodding scanner
  AssemblyParams assembly;
  bool keep_intensity = false;

  void validate() const;
};

struct BagScan {
  PointCloud cloud;                               // scanner frame (PointCloud2) or robot frame (nodding)
  Transform T_odom_scan = Transform::Identity();  // pose guess of the cloud's frame
  double stamp = 0.0;                             // s since the epoch (the bag's clock)
  std::string frame_id;                           // the cloud's frame
  std::size_t message_index = 0;                  // first message of the scan in the bag
};

struct BagScanSet {
  std::string file;
  std::string kind;         // "pointcloud2" or "nodding"
  std::string scan_topic;   // the topic the scans came from
  std::string pose_source;  // "odometry /odom", "tf odom -> base_link" or "none"
  std::string odom_frame, base_frame, sensor_frame;
  std::vector<BagScan> scans;
  std::size_t dropped_points = 0;  // non-finite points dropped
  std::size_t payload_bytes = 0;   // PointCloud2 data bytes decoded
};

// Reads the bag twice (poses and tf first, then the scans). Throws ParseError
// naming the file, topic and message for missing or ambiguous topics, clocks going
// backwards, scans without a pose or without a tf path to the scanner frame.
BagScanSet read_bag_scans(BagReader& bag, const BagScanSourceParams& params);

}  // namespace rescuemap
