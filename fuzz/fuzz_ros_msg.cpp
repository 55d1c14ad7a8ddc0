// libFuzzer target for the message decoders alone: byte 0 picks the type and the
// encoding (ROS 1 or CDR), the rest is the serialised message.

#include <cstddef>
#include <cstdint>

#include "rescuemap/core/error.hpp"
#include "rescuemap/io/bag/ros_messages.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace rescuemap;
  if (size == 0) return 0;
  static const char* types[6] = {kPointCloud2Type, kOdometryType, kTfMessageType, kLaserScanType, kJointStateType,
                                 kImuType};
  BagConnection c;
  c.topic = "/fuzz";
  c.type = types[(data[0] >> 1) % 6];
  c.encoding = (data[0] & 1) ? MessageEncoding::kCdr : MessageEncoding::kRos1;
  c.encoding_name = (data[0] & 1) ? "cdr" : "ros1";
  BagMessageView m;
  m.connection = &c;
  m.data = std::span<const std::uint8_t>(data + 1, size - 1);
  try {
    switch ((data[0] >> 1) % 6) {
      case 0: {
        PointCloud2Params pc;
        pc.keep_time = (data[0] & 0x80) != 0;  // the per-point time field too (--deskew)
        (void)decode_point_cloud2(m, "fuzz", pc);
        break;
      }
      case 1: (void)decode_odometry(m, "fuzz"); break;
      case 2: (void)decode_tf_message(m, "fuzz"); break;
      case 3: (void)decode_laser_scan(m, "fuzz"); break;
      case 4: (void)decode_joint_state(m, "fuzz"); break;
      default: (void)decode_imu(m, "fuzz"); break;
    }
  } catch (const ParseError&) {
  }
  return 0;
}
