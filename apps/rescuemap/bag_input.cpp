// ROS bags as command input (bag_input.hpp).

#include "bag_input.hpp"

#include <cstdio>
#include <filesystem>

#include <fmt/core.h>

#include "command.hpp"
#include "rescuemap/core/error.hpp"
#include "rescuemap/io/atomic_file.hpp"
#include "rescuemap/io/bag/bag_reader.hpp"
#include "rescuemap/io/cloud_io.hpp"
#include "rescuemap/io/trajectory_io.hpp"

namespace rescuemap::app {

namespace fs = std::filesystem;
using nlohmann::json;

BagScanSourceParams BagCli::params() const {
  BagScanSourceParams p;
  p.cloud_topic = cloud_topic;
  p.scan_topic = scan_topic;
  p.tilt_joint = tilt_joint;
  p.tilt_frame = tilt_frame;
  p.imu_topic = imu_topic;
  p.deskew = deskew;
  p.odom_topic = odom_topic;
  p.base_frame = base_frame;
  p.odom_frame = odom_frame;
  p.start_s = start_time;
  p.end_s = end_time;
  p.assembly.actuator_latency_s = tilt_latency;
  return p;
}

void add_bag_flags(CLI::App& sub, BagCli& c) {
  const char* g = "ROS bag input (.bag, .db3 or a rosbag2 directory, .mcap)";
  sub.add_option("--cloud-topic", c.cloud_topic, "bag: sensor_msgs/PointCloud2 topic, one message per scan (default: "
                                                 "the only one)")->group(g);
  sub.add_option("--scan-topic", c.scan_topic, "bag: sensor_msgs/LaserScan topic of a nodding scanner, assembled "
                                               "into one 3D scan per nod")->group(g);
  sub.add_option("--tilt-joint", c.tilt_joint, "bag: sensor_msgs/JointState joint with the tilt angle (rad; default: "
                                               "the only joint)")->group(g);
  sub.add_option("--imu-topic", c.imu_topic, "bag: sensor_msgs/Imu topic: roll and pitch of the pose guesses from its "
                                             "orientation (slerped to each scan), yaw and position from odometry")
      ->group(g);
  sub.add_flag("--deskew", c.deskew, "bag: move each PointCloud2 point to the cloud's stamp with the odometry at its "
                                     "per-point time (field time, t, timestamp or offset_time)")
      ->group(g);
  sub.add_option("--tilt-frame", c.tilt_frame, "bag: the tilt link's frame: the tilt angle from /tf parent -> FRAME "
                                               "(T_robot_tilt * Ry(angle)) instead of a JointState")
      ->group(g);
  sub.add_option("--odom-topic", c.odom_topic, "bag: nav_msgs/Odometry topic for the pose guesses (default: the only "
                                               "one; none: identity)")->group(g);
  sub.add_option("--base-frame", c.base_frame, "bag: robot frame (default: the odometry's child_frame_id)")->group(g);
  sub.add_option("--odom-frame", c.odom_frame, "bag: take pose guesses from /tf odom-frame -> base-frame instead of "
                                               "an Odometry topic")->group(g);
  sub.add_option("--start-time", c.start_time, "bag: skip scans before this many seconds after the bag's start")->group(g);
  sub.add_option("--end-time", c.end_time, "bag: skip scans after this many seconds after the bag's start")->group(g);
  sub.add_option("--tilt-latency", c.tilt_latency, "bag: latency of the tilt readings, s, [0, 1] (a reading stamped t "
                                                   "is the angle at t - latency)")->group(g);
}

json bag_info_json(const std::string& path) {
  auto bag = open_bag(path);
  const BagSummary s = bag->summarize();
  json topics = json::array();
  for (const TopicSummary& t : s.topics)
    topics.push_back(json{{"topic", t.topic},
                          {"type", t.type},
                          {"encoding", t.encoding},
                          {"count", t.count},
                          {"first_stamp", static_cast<double>(t.first_ns) * 1e-9},
                          {"last_stamp", static_cast<double>(t.last_ns) * 1e-9}});
  return json{{"path", path},
              {"format", bag_format_name(s.format)},
              {"detail", s.detail},
              {"messages", s.messages},
              {"start", static_cast<double>(s.start_ns) * 1e-9},
              {"end", static_cast<double>(s.end_ns) * 1e-9},
              {"duration_s", s.duration_s()},
              {"topics", topics}};
}

void print_bag_info(const json& j) {
  fmt::print("{}: {} ({})\n", j["path"].get<std::string>(), j["format"].get<std::string>(), j["detail"].get<std::string>());
  fmt::print("  messages: {}, start {:.6f} s, end {:.6f} s, duration {:.3f} s\n", j["messages"].get<std::size_t>(),
             j["start"].get<double>(), j["end"].get<double>(), j["duration_s"].get<double>());
  for (const json& t : j["topics"])
    fmt::print("  {:<28} {:<28} {:>8} msgs  {}\n", t["topic"].get<std::string>(), t["type"].get<std::string>(),
               t["count"].get<std::size_t>(), t["encoding"].get<std::string>());
}

json bag_scan_set_json(const BagScanSet& s) {
  return json{{"file", s.file},
              {"kind", s.kind},
              {"topic", s.scan_topic},
              {"pose_source", s.pose_source},
              {"odom_frame", s.odom_frame},
              {"base_frame", s.base_frame},
              {"sensor_frame", s.sensor_frame},
              {"scans", s.scans.size()},
              {"dropped_non_finite", s.dropped_points}};
}

int convert_bag(const std::string& input, const std::string& out_dir, const BagCli& c, const std::string& ext) {
  auto bag = open_bag(input);
  const BagScanSet set = read_bag_scans(*bag, c.params());
  fs::create_directories(out_dir);
  Trajectory traj;
  for (std::size_t k = 0; k < set.scans.size(); ++k) {
    const BagScan& s = set.scans[k];
    write_cloud(fs::path(out_dir) / fmt::format("scan{:03d}{}", k, ext), s.cloud);
    traj.stamps.push_back(s.stamp);
    traj.poses.push_back(s.T_odom_scan);
  }
  write_tum(fs::path(out_dir) / "poses.tum", traj);
  json j = bag_scan_set_json(set);
  write_file_atomic(fs::path(out_dir) / "bag.json", j.dump(2) + "\n");
  fmt::print("{}: {} scans from {} ({}) -> {}/scanNNN{} + poses.tum\n", input, set.scans.size(), set.scan_topic,
             set.pose_source, out_dir, ext);
  return kExitOk;
}

}  // namespace rescuemap::app
