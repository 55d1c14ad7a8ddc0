#pragma once
// ROS bags (.bag, .db3 / rosbag2 directory, .mcap) as the input of map, info and
// convert: the shared flags (topics, frames, time window) and the per-command
// pieces, so that each command's file only gains a short branch.

#include <string>

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include "rescuemap/io/bag/bag_scan_source.hpp"

namespace rescuemap::app {

struct BagCli {
  std::string cloud_topic, scan_topic, tilt_joint, tilt_frame, imu_topic, odom_topic, base_frame, odom_frame;
  bool deskew = false;
  double start_time = -1.0, end_time = -1.0;  // s after the bag's first message
  double tilt_latency = 0.0;                  // s, the tilt readings' latency (AssemblyParams)

  BagScanSourceParams params() const;
};

// --cloud-topic, --scan-topic, --tilt-joint, --tilt-frame, --imu-topic, --odom-topic, --base-frame, --odom-frame,
// --start-time, --end-time, --tilt-latency.
void add_bag_flags(CLI::App& sub, BagCli& c);

// `info` of a bag: format, topics with types and counts, duration.
nlohmann::json bag_info_json(const std::string& path);
void print_bag_info(const nlohmann::json& j);

// What the map report says about the bag the scans came from (topics, frames, pose source).
nlohmann::json bag_scan_set_json(const BagScanSet& s);

// `convert BAG out_dir/`: scanNNN.<ext> (the scanner frame, metres) + poses.tum
// (T_odom_scan with the bag's stamps) + bag.json (frames, topics).
int convert_bag(const std::string& input, const std::string& out_dir, const BagCli& c, const std::string& ext);

}  // namespace rescuemap::app
