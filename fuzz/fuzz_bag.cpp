// libFuzzer target for the ROS 1 bag and MCAP readers (RESCUEMAP_FUZZ_FORMAT
// kRos1 or kMcap) and the message decoders behind them: every message of a
// known type is decoded. Only ParseError may come out.

#include <cstddef>
#include <cstdint>
#include <vector>

#include "rescuemap/core/error.hpp"
#include "rescuemap/io/bag/bag_reader.hpp"
#include "rescuemap/io/bag/ros_messages.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace rescuemap;
  std::vector<std::uint8_t> bytes(data, data + size);
  try {
#if RESCUEMAP_FUZZ_FORMAT == 1
    auto bag = open_ros1_bag_bytes(std::move(bytes), "fuzz.bag");
#else
    auto bag = open_mcap_bytes(std::move(bytes), "fuzz.mcap");
#endif
    bag->read([&](const BagMessageView& m) {
      const std::string& t = m.connection->type;
      try {
        if (t == kPointCloud2Type) (void)decode_point_cloud2(m, "m");
        else if (t == kOdometryType) (void)decode_odometry(m, "m");
        else if (t == kTfMessageType) (void)decode_tf_message(m, "m");
        else if (t == kLaserScanType) (void)decode_laser_scan(m, "m");
        else if (t == kJointStateType) (void)decode_joint_state(m, "m");
      } catch (const ParseError&) {
      }
      return true;
    });
  } catch (const ParseError&) {
  }
  return 0;
}
