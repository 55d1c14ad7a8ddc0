#pragma once
// Reading robot recordings: ROS 1 bags (format 2.0), ROS 2 sqlite3 bags (.db3 +
// metadata.yaml) and MCAP files, behind one interface. A reader lists the
// connections (topic, type, encoding) and hands out the raw serialised messages
// in file order; io/bag/ros_messages.hpp decodes the few types rescuemap uses.
// Why our own readers and not Debian's librosbag-storage: docs/ros.md.
//
// Every structural error (truncated record, length beyond the file, bad CRC,
// unknown compression) throws ParseError with the file and the byte offset of
// the record; no allocation is sized by a header before it is checked against
// the bytes that are really there.

#include <cstdint>
#include <filesystem>
#include <functional>
#include <memory>
#include <span>
#include <string>
#include <vector>

namespace rescuemap {

enum class BagFormat { kRos1, kRos2Sqlite, kMcap };
const char* bag_format_name(BagFormat f);

// How a connection's messages are serialised.
enum class MessageEncoding { kRos1, kCdr, kOther };

struct BagConnection {
  std::uint32_t id = 0;
  std::string topic;
  std::string type;        // "sensor_msgs/PointCloud2" (ROS 2's "sensor_msgs/msg/PointCloud2" is normalised to this)
  MessageEncoding encoding = MessageEncoding::kOther;
  std::string encoding_name;  // as written: "ros1", "cdr", ...
  std::string md5sum;      // ROS 1 only (empty otherwise)
  std::string definition;  // message definition text, when the file carries one
};

// One message as stored; `data` points into the reader's buffers and is valid
// only during the callback.
struct BagMessageView {
  const BagConnection* connection = nullptr;
  std::int64_t stamp_ns = 0;   // receive (log) time, ns since the epoch
  std::size_t index = 0;       // position among all messages of the file, 0-based
  std::uint64_t offset = 0;    // byte offset of the record (ROS 1, MCAP: in the file, or in the chunk's
                               // uncompressed data when in_chunk); sqlite: the row id
  bool in_chunk = false;
  bool offset_is_row = false;      // sqlite: `offset` is the messages table's row id
  std::uint64_t chunk_offset = 0;  // file offset of the enclosing chunk record, when in_chunk
  std::span<const std::uint8_t> data;
};

// Where a message came from, for error messages: "run.bag: topic /scan, message 17 (chunk at byte 4096, offset 312)".
std::string describe_message(const std::string& file, const BagMessageView& m);

struct TopicSummary {
  std::string topic, type, encoding;
  std::size_t count = 0;
  std::int64_t first_ns = 0, last_ns = 0;
};

struct BagSummary {
  BagFormat format = BagFormat::kRos1;
  std::string detail;  // "ROS 1 bag 2.0, chunks: lz4 3, none 1", ...
  std::vector<TopicSummary> topics;  // sorted by topic
  std::size_t messages = 0;
  std::int64_t start_ns = 0, end_ns = 0;  // over all messages (0 when empty)
  double duration_s() const { return (static_cast<double>(end_ns) - static_cast<double>(start_ns)) * 1e-9; }
};

class BagReader {
 public:
  virtual ~BagReader() = default;
  virtual BagFormat format() const = 0;
  const std::string& file() const { return file_; }
  // Visits every message in file order (sqlite: timestamp order); the callback
  // returns false to stop early. Every chunk is decompressed: neither format has a
  // per-chunk topic list we would trust over the chunk itself.
  using Visitor = std::function<bool(const BagMessageView&)>;
  virtual void read(const Visitor& visit) = 0;
  // Every connection seen so far: complete after one read() (ROS 1 and MCAP declare
  // them inside the data; sqlite before it).
  virtual std::vector<const BagConnection*> connections() const = 0;
  // One pass over the file counting messages per topic.
  BagSummary summarize();

 protected:
  explicit BagReader(std::string file) : file_(std::move(file)) {}
  std::string file_;
  virtual std::string format_detail() const { return bag_format_name(format()); }
};

// True for a path that names a bag: *.bag, *.mcap, *.db3, or a directory holding
// metadata.yaml (a ROS 2 bag directory). Decided by name, then by magic bytes.
bool is_bag_path(const std::filesystem::path& path);

// Opens by content (ROS 1 / MCAP magic; SQLite header; a directory with metadata.yaml).
// Throws ParseError for anything else.
std::unique_ptr<BagReader> open_bag(const std::filesystem::path& path);

// The format readers over bytes in memory (tests, fuzzers); `name` is used in errors.
std::unique_ptr<BagReader> open_ros1_bag_bytes(std::vector<std::uint8_t> bytes, std::string name);
std::unique_ptr<BagReader> open_mcap_bytes(std::vector<std::uint8_t> bytes, std::string name);

}  // namespace rescuemap
