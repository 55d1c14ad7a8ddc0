#pragma once
// Message definitions the bag writers store with each topic (bag_writer.cpp):
// ROS 1 bags need the genmsg full text in every connection header, MCAP and
// rosbag2 a schema per type.

namespace rescuemap::bag_detail {

extern const char* const kRos1LaserScanDefinition;
extern const char* const kRos1JointStateDefinition;
extern const char* const kRos1OdometryDefinition;
extern const char* const kRos1TfMessageDefinition;

}  // namespace rescuemap::bag_detail
