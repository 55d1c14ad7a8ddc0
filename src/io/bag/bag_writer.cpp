// ROS bag writers (io/bag/bag_writer.hpp): ROS 1 format 2.0, rosbag2 sqlite3 and
// MCAP, uncompressed, and the message encoders they take.

#include "rescuemap/io/bag/bag_writer.hpp"

#include <sqlite3.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <fstream>
#include <map>
#include <set>
#include <stdexcept>

#include <Eigen/Geometry>

#include "rescuemap/core/error.hpp"
#include "rescuemap/io/io_error.hpp"
#include "rescuemap/sensor/pose6.hpp"
#include "ros_definitions.hpp"

namespace rescuemap {

namespace fs = std::filesystem;

namespace {

// ---- serialisation --------------------------------------------------------------

// Little-endian primitives, ROS 1 packed or CDR aligned: CDR aligns each
// primitive to its own size counted from the end of the 4-byte encapsulation
// header (XCDR1, as rosbag2 and our reader do).
class BagMsgOut {
 public:
  explicit BagMsgOut(MessageEncoding e) : cdr_(e == MessageEncoding::kCdr) {
    if (cdr_) bytes_ = {0x00, 0x01, 0x00, 0x00};  // CDR_LE
  }
  template <typename T>
  void put(T v) {
    align(sizeof(T));
    const auto* p = reinterpret_cast<const std::uint8_t*>(&v);
    bytes_.insert(bytes_.end(), p, p + sizeof(T));  // x86/ARM hosts: little-endian already
  }
  void str(const std::string& s) {
    put<std::uint32_t>(static_cast<std::uint32_t>(s.size() + (cdr_ ? 1 : 0)));  // CDR counts the NUL
    bytes_.insert(bytes_.end(), s.begin(), s.end());
    if (cdr_) bytes_.push_back(0);
  }
  void header(const RosHeader& h, std::uint32_t seq) {
    if (!cdr_) put<std::uint32_t>(seq);  // ROS 1's Header has a seq; ROS 2's does not
    const std::int64_t sec = h.stamp_ns >= 0 ? h.stamp_ns / 1'000'000'000 : -((-h.stamp_ns + 999'999'999) / 1'000'000'000);
    const std::int64_t nsec = h.stamp_ns - sec * 1'000'000'000;
    if (cdr_)
      put<std::int32_t>(static_cast<std::int32_t>(sec));
    else
      put<std::uint32_t>(static_cast<std::uint32_t>(sec));
    put<std::uint32_t>(static_cast<std::uint32_t>(nsec));
    str(h.frame_id);
  }
  template <typename T>
  void seq(const std::vector<T>& v) {
    put<std::uint32_t>(static_cast<std::uint32_t>(v.size()));
    for (const T& x : v) put<T>(x);
  }
  std::vector<std::uint8_t> take() { return std::move(bytes_); }

 private:
  void align(std::size_t n) {
    if (!cdr_) return;
    while ((bytes_.size() - 4) % n != 0) bytes_.push_back(0);
  }
  bool cdr_;
  std::vector<std::uint8_t> bytes_;
};

void require_writable_encoding(MessageEncoding e) {
  if (e != MessageEncoding::kRos1 && e != MessageEncoding::kCdr)
    throw InvalidArgument("bag writer: messages are written as ROS 1 or CDR only");
}

// ---- ROS 1 bag 2.0 --------------------------------------------------------------

void ros1_field(std::string& h, const std::string& name, const void* value, std::size_t n) {
  const auto len = static_cast<std::uint32_t>(name.size() + 1 + n);
  h.append(reinterpret_cast<const char*>(&len), 4);
  h += name;
  h += '=';
  h.append(static_cast<const char*>(value), n);
}
void ros1_field(std::string& h, const std::string& name, const std::string& v) { ros1_field(h, name, v.data(), v.size()); }
template <typename T>
void ros1_field_num(std::string& h, const std::string& name, T v) {
  ros1_field(h, name, &v, sizeof v);
}
void ros1_record(std::string& out, const std::string& header, const std::string& data) {
  const auto hl = static_cast<std::uint32_t>(header.size()), dl = static_cast<std::uint32_t>(data.size());
  out.append(reinterpret_cast<const char*>(&hl), 4);
  out += header;
  out.append(reinterpret_cast<const char*>(&dl), 4);
  out += data;
}
std::uint64_t ros1_time(std::int64_t ns) {
  // ROS 1 time: u32 sec then u32 nsec (little-endian), i.e. one u64 with sec in the low half.
  const auto sec = static_cast<std::uint64_t>(ns / 1'000'000'000), nsec = static_cast<std::uint64_t>(ns % 1'000'000'000);
  return sec | (nsec << 32);
}

struct Ros1Topic {
  std::uint32_t conn = 0;
  std::string type, md5, definition;
};

class Ros1BagWriter final : public BagWriter {
 public:
  explicit Ros1BagWriter(const fs::path& path) : path_(path), f_(path, std::ios::binary | std::ios::trunc) {
    if (!f_) throw IoError(path.string() + ": cannot create: " + std::strerror(errno));
    f_ << "#ROSBAG V2.0\n";
    write_bag_header(0, 0, 0);  // rewritten by close()
  }
  ~Ros1BagWriter() override {
    try {
      close();
    } catch (...) {
    }
  }
  MessageEncoding encoding() const override { return MessageEncoding::kRos1; }
  void add_topic(const std::string& topic, const std::string& type) override {
    if (topics_.count(topic)) throw InvalidArgument("bag writer: topic " + topic + " added twice");
    Ros1Topic t;
    t.conn = static_cast<std::uint32_t>(topics_.size());
    t.type = type;
    t.md5 = ros1_md5sum(type);
    if (type == kLaserScanType) t.definition = bag_detail::kRos1LaserScanDefinition;
    else if (type == kJointStateType) t.definition = bag_detail::kRos1JointStateDefinition;
    else if (type == kOdometryType) t.definition = bag_detail::kRos1OdometryDefinition;
    else if (type == kTfMessageType) t.definition = bag_detail::kRos1TfMessageDefinition;
    else throw InvalidArgument("bag writer: no ROS 1 definition of " + type + " here");
    topics_.emplace(topic, std::move(t));
  }
  void write(const std::string& topic, std::int64_t stamp_ns, std::span<const std::uint8_t> data) override {
    auto it = topics_.find(topic);
    if (it == topics_.end()) throw InvalidArgument("bag writer: topic " + topic + " was not added");
    if (stamp_ns < 0 || stamp_ns / 1'000'000'000 > 0xFFFFFFFFll)
      throw InvalidArgument("bag writer: stamp " + std::to_string(stamp_ns) + " ns is outside ROS 1 time");
    const Ros1Topic& t = it->second;
    if (!in_chunk_.count(t.conn)) {
      // A connection's record precedes its first message (rosbag does the same).
      chunk_ += connection_record(topic, t);
      in_chunk_.emplace(t.conn);
      written_conns_.emplace(t.conn);
    }
    std::string h;
    ros1_field_num<std::uint8_t>(h, "op", 0x02);
    ros1_field_num<std::uint32_t>(h, "conn", t.conn);
    ros1_field_num<std::uint64_t>(h, "time", ros1_time(stamp_ns));
    index_[t.conn].emplace_back(ros1_time(stamp_ns), static_cast<std::uint32_t>(chunk_.size()));
    ros1_record(chunk_, h, std::string(reinterpret_cast<const char*>(data.data()), data.size()));
    chunk_start_ = chunk_count_msgs_ == 0 ? stamp_ns : std::min(chunk_start_, stamp_ns);
    chunk_end_ = chunk_count_msgs_ == 0 ? stamp_ns : std::max(chunk_end_, stamp_ns);
    ++chunk_count_msgs_;
    if (chunk_.size() >= kChunkThreshold) flush_chunk();
  }
  void close() override {
    if (closed_) return;
    closed_ = true;
    flush_chunk();
    const auto index_pos = static_cast<std::uint64_t>(f_.tellp());
    std::string tail;
    for (const auto& [topic, t] : topics_)
      if (written_conns_.count(t.conn)) tail += connection_record(topic, t);
    for (const ChunkInfo& c : chunks_) {
      std::string h, d;
      ros1_field_num<std::uint8_t>(h, "op", 0x06);
      ros1_field_num<std::uint32_t>(h, "ver", 1);
      ros1_field_num<std::uint64_t>(h, "chunk_pos", c.pos);
      ros1_field_num<std::uint64_t>(h, "start_time", ros1_time(c.start));
      ros1_field_num<std::uint64_t>(h, "end_time", ros1_time(c.end));
      ros1_field_num<std::uint32_t>(h, "count", static_cast<std::uint32_t>(c.counts.size()));
      for (const auto& [conn, n] : c.counts) {
        d.append(reinterpret_cast<const char*>(&conn), 4);
        d.append(reinterpret_cast<const char*>(&n), 4);
      }
      ros1_record(tail, h, d);
    }
    f_.write(tail.data(), static_cast<std::streamsize>(tail.size()));
    f_.seekp(13);
    write_bag_header(index_pos, static_cast<std::uint32_t>(written_conns_.size()),
                     static_cast<std::uint32_t>(chunks_.size()));
    f_.close();
    if (!f_) throw IoError(path_.string() + ": write failed");
  }

 private:
  static constexpr std::size_t kChunkThreshold = 768 * 1024;
  struct ChunkInfo {
    std::uint64_t pos = 0;
    std::int64_t start = 0, end = 0;
    std::map<std::uint32_t, std::uint32_t> counts;
  };

  void write_bag_header(std::uint64_t index_pos, std::uint32_t conns, std::uint32_t chunks) {
    std::string h, rec;
    ros1_field_num<std::uint8_t>(h, "op", 0x03);
    ros1_field_num<std::uint64_t>(h, "index_pos", index_pos);
    ros1_field_num<std::uint32_t>(h, "conn_count", conns);
    ros1_field_num<std::uint32_t>(h, "chunk_count", chunks);
    // The bag header record is padded to 4096 bytes so that it can be rewritten in place.
    ros1_record(rec, h, std::string(4096 - 8 - h.size(), ' '));
    f_.write(rec.data(), static_cast<std::streamsize>(rec.size()));
  }
  static std::string connection_record(const std::string& topic, const Ros1Topic& t) {
    std::string h, d, rec;
    ros1_field_num<std::uint8_t>(h, "op", 0x07);
    ros1_field_num<std::uint32_t>(h, "conn", t.conn);
    ros1_field(h, "topic", topic);
    ros1_field(d, "topic", topic);
    ros1_field(d, "type", t.type);
    ros1_field(d, "md5sum", t.md5);
    ros1_field(d, "message_definition", t.definition);
    ros1_field(d, "callerid", std::string("/rescuemap_simulate"));
    ros1_field(d, "latching", std::string("0"));
    ros1_record(rec, h, d);
    return rec;
  }
  void flush_chunk() {
    if (chunk_count_msgs_ == 0) return;
    ChunkInfo info;
    info.pos = static_cast<std::uint64_t>(f_.tellp());
    info.start = chunk_start_;
    info.end = chunk_end_;
    std::string h, out;
    ros1_field_num<std::uint8_t>(h, "op", 0x05);
    ros1_field(h, "compression", std::string("none"));
    ros1_field_num<std::uint32_t>(h, "size", static_cast<std::uint32_t>(chunk_.size()));
    ros1_record(out, h, chunk_);
    // Index data records (ver 1): per connection, (time, offset in the chunk) of every message.
    for (const auto& [conn, entries] : index_) {
      std::string ih, id;
      ros1_field_num<std::uint8_t>(ih, "op", 0x04);
      ros1_field_num<std::uint32_t>(ih, "ver", 1);
      ros1_field_num<std::uint32_t>(ih, "conn", conn);
      ros1_field_num<std::uint32_t>(ih, "count", static_cast<std::uint32_t>(entries.size()));
      for (const auto& [time, off] : entries) {
        id.append(reinterpret_cast<const char*>(&time), 8);
        id.append(reinterpret_cast<const char*>(&off), 4);
      }
      ros1_record(out, ih, id);
      info.counts[conn] = static_cast<std::uint32_t>(entries.size());
    }
    f_.write(out.data(), static_cast<std::streamsize>(out.size()));
    if (!f_) throw IoError(path_.string() + ": write failed");
    chunks_.push_back(std::move(info));
    chunk_.clear();
    index_.clear();
    in_chunk_.clear();
    chunk_count_msgs_ = 0;
  }

  fs::path path_;
  std::ofstream f_;
  std::map<std::string, Ros1Topic> topics_;
  std::string chunk_;
  std::map<std::uint32_t, std::vector<std::pair<std::uint64_t, std::uint32_t>>> index_;
  std::set<std::uint32_t> in_chunk_, written_conns_;
  std::size_t chunk_count_msgs_ = 0;
  std::int64_t chunk_start_ = 0, chunk_end_ = 0;
  std::vector<ChunkInfo> chunks_;
  bool closed_ = false;
};

// ---- ROS 2 definitions for MCAP schemas / rosbag2 ----------------------------------

std::string ros2_type_name(const std::string& type) {
  // sensor_msgs/LaserScan -> sensor_msgs/msg/LaserScan
  const auto slash = type.find('/');
  return type.substr(0, slash) + "/msg" + type.substr(slash);
}

// ros2msg schema text (the .msg files of ROS 2 Humble, comments left out, with
// their dependencies after "MSG:" separators as ros2 bag record stores them).
std::string ros2_definition(const std::string& type) {
  const std::string sep = "\n================================================================================\n";
  const std::string header = "MSG: std_msgs/Header\nbuiltin_interfaces/Time stamp\nstring frame_id\n";
  if (type == kLaserScanType)
    return "std_msgs/Header header\nfloat32 angle_min\nfloat32 angle_max\nfloat32 angle_increment\n"
           "float32 time_increment\nfloat32 scan_time\nfloat32 range_min\nfloat32 range_max\nfloat32[] ranges\n"
           "float32[] intensities\n" + sep + header;
  if (type == kJointStateType)
    return "std_msgs/Header header\nstring[] name\nfloat64[] position\nfloat64[] velocity\nfloat64[] effort\n" + sep +
           header;
  if (type == kOdometryType)
    return "std_msgs/Header header\nstring child_frame_id\ngeometry_msgs/PoseWithCovariance pose\n"
           "geometry_msgs/TwistWithCovariance twist\n" + sep + header + sep +
           "MSG: geometry_msgs/PoseWithCovariance\nPose pose\nfloat64[36] covariance\n" + sep +
           "MSG: geometry_msgs/Pose\nPoint position\nQuaternion orientation\n" + sep +
           "MSG: geometry_msgs/Point\nfloat64 x\nfloat64 y\nfloat64 z\n" + sep +
           "MSG: geometry_msgs/Quaternion\nfloat64 x 0\nfloat64 y 0\nfloat64 z 0\nfloat64 w 1\n" + sep +
           "MSG: geometry_msgs/TwistWithCovariance\nTwist twist\nfloat64[36] covariance\n" + sep +
           "MSG: geometry_msgs/Twist\nVector3 linear\nVector3 angular\n" + sep +
           "MSG: geometry_msgs/Vector3\nfloat64 x\nfloat64 y\nfloat64 z\n";
  if (type == kTfMessageType)
    return "geometry_msgs/TransformStamped[] transforms\n" + sep +
           "MSG: geometry_msgs/TransformStamped\nstd_msgs/Header header\nstring child_frame_id\nTransform transform\n" +
           sep + header + sep + "MSG: geometry_msgs/Transform\nVector3 translation\nQuaternion rotation\n" + sep +
           "MSG: geometry_msgs/Vector3\nfloat64 x\nfloat64 y\nfloat64 z\n" + sep +
           "MSG: geometry_msgs/Quaternion\nfloat64 x 0\nfloat64 y 0\nfloat64 z 0\nfloat64 w 1\n";
  throw InvalidArgument("bag writer: no ROS 2 definition of " + type + " here");
}

// ---- MCAP ---------------------------------------------------------------------------

class McapBagWriter final : public BagWriter {
 public:
  explicit McapBagWriter(const fs::path& path) : path_(path), f_(path, std::ios::binary | std::ios::trunc) {
    if (!f_) throw IoError(path.string() + ": cannot create: " + std::strerror(errno));
    f_.write("\x89MCAP0\r\n", 8);
    std::string r;
    mstr(r, "ros2");
    mstr(r, "rescuemap");
    record(0x01, r);  // Header: profile, library
  }
  ~McapBagWriter() override {
    try {
      close();
    } catch (...) {
    }
  }
  MessageEncoding encoding() const override { return MessageEncoding::kCdr; }
  void add_topic(const std::string& topic, const std::string& type) override {
    if (channels_.count(topic)) throw InvalidArgument("bag writer: topic " + topic + " added twice");
    std::uint16_t schema = 0;
    if (auto it = schemas_.find(type); it != schemas_.end()) {
      schema = it->second;
    } else {
      schema = static_cast<std::uint16_t>(schemas_.size() + 1);  // 0 is reserved
      std::string r;
      put(r, schema);
      mstr(r, ros2_type_name(type));
      mstr(r, "ros2msg");
      mstr(r, ros2_definition(type));
      record(0x03, r);  // Schema
      schemas_.emplace(type, schema);
    }
    const auto id = static_cast<std::uint16_t>(channels_.size() + 1);
    std::string r;
    put(r, id);
    put(r, schema);
    mstr(r, topic);
    mstr(r, "cdr");
    put<std::uint32_t>(r, 0);  // metadata: empty map
    record(0x04, r);           // Channel
    channels_.emplace(topic, Chan{id, 0});
  }
  void write(const std::string& topic, std::int64_t stamp_ns, std::span<const std::uint8_t> data) override {
    auto it = channels_.find(topic);
    if (it == channels_.end()) throw InvalidArgument("bag writer: topic " + topic + " was not added");
    if (stamp_ns < 0) throw InvalidArgument("bag writer: negative stamp");
    std::string r;
    put(r, it->second.id);
    put(r, it->second.sequence++);
    put(r, static_cast<std::uint64_t>(stamp_ns));  // log time
    put(r, static_cast<std::uint64_t>(stamp_ns));  // publish time
    r.append(reinterpret_cast<const char*>(data.data()), data.size());
    record(0x05, r);
  }
  void close() override {
    if (closed_) return;
    closed_ = true;
    std::string r;
    put<std::uint32_t>(r, 0);  // Data End: data section CRC not computed (0, as the spec allows)
    record(0x0F, r);
    r.clear();
    put<std::uint64_t>(r, 0);  // Footer: no summary section
    put<std::uint64_t>(r, 0);
    put<std::uint32_t>(r, 0);
    record(0x02, r);
    f_.write("\x89MCAP0\r\n", 8);
    f_.close();
    if (!f_) throw IoError(path_.string() + ": write failed");
  }

 private:
  struct Chan {
    std::uint16_t id;
    std::uint32_t sequence;
  };
  template <typename T>
  static void put(std::string& s, T v) {
    s.append(reinterpret_cast<const char*>(&v), sizeof v);
  }
  static void mstr(std::string& s, const std::string& v) {
    put<std::uint32_t>(s, static_cast<std::uint32_t>(v.size()));
    s += v;
  }
  void record(std::uint8_t op, const std::string& content) {
    const auto n = static_cast<std::uint64_t>(content.size());
    f_.put(static_cast<char>(op));
    f_.write(reinterpret_cast<const char*>(&n), 8);
    f_.write(content.data(), static_cast<std::streamsize>(content.size()));
    if (!f_) throw IoError(path_.string() + ": write failed");
  }
  fs::path path_;
  std::ofstream f_;
  std::map<std::string, std::uint16_t> schemas_;
  std::map<std::string, Chan> channels_;
  bool closed_ = false;
};

// ---- rosbag2 sqlite3 -------------------------------------------------------------------

class SqliteBagWriter final : public BagWriter {
 public:
  explicit SqliteBagWriter(const fs::path& path) {
    if (path.extension() == ".db3") {
      db_path_ = path;
    } else {
      dir_ = path;
      std::error_code ec;
      fs::create_directories(path, ec);
      if (ec) throw IoError(path.string() + ": cannot create directory: " + ec.message());
      db_path_ = path / (path.filename().string() + "_0.db3");
    }
    std::error_code ec;
    fs::remove(db_path_, ec);
    if (sqlite3_open(db_path_.c_str(), &db_) != SQLITE_OK) fail("cannot create");
    // rosbag2's schema (rosbag2_storage_default_plugins, sqlite_storage.cpp).
    exec("PRAGMA journal_mode=MEMORY; PRAGMA synchronous=OFF; BEGIN;"
         "CREATE TABLE schema(schema_version INTEGER PRIMARY KEY, ros_distro TEXT NOT NULL);"
         "INSERT INTO schema VALUES(3, 'humble');"
         "CREATE TABLE topics(id INTEGER PRIMARY KEY, name TEXT NOT NULL, type TEXT NOT NULL, "
         "serialization_format TEXT NOT NULL, offered_qos_profiles TEXT NOT NULL);"
         "CREATE TABLE messages(id INTEGER PRIMARY KEY, topic_id INTEGER NOT NULL, timestamp INTEGER NOT NULL, "
         "data BLOB NOT NULL);"
         "CREATE INDEX timestamp_idx ON messages (timestamp ASC);");
    if (sqlite3_prepare_v2(db_, "INSERT INTO messages (topic_id, timestamp, data) VALUES (?, ?, ?)", -1, &insert_,
                           nullptr) != SQLITE_OK)
      fail("prepare");
  }
  ~SqliteBagWriter() override {
    try {
      close();
    } catch (...) {
    }
    sqlite3_finalize(insert_);
    sqlite3_close(db_);
  }
  MessageEncoding encoding() const override { return MessageEncoding::kCdr; }
  void add_topic(const std::string& topic, const std::string& type) override {
    if (topics_.count(topic)) throw InvalidArgument("bag writer: topic " + topic + " added twice");
    const auto id = static_cast<std::int64_t>(topics_.size() + 1);
    sqlite3_stmt* st = nullptr;
    if (sqlite3_prepare_v2(db_, "INSERT INTO topics VALUES (?, ?, ?, 'cdr', '')", -1, &st, nullptr) != SQLITE_OK)
      fail("prepare");
    const std::string t2 = ros2_type_name(type);
    sqlite3_bind_int64(st, 1, id);
    sqlite3_bind_text(st, 2, topic.c_str(), -1, SQLITE_TRANSIENT);
    sqlite3_bind_text(st, 3, t2.c_str(), -1, SQLITE_TRANSIENT);
    const int rc = sqlite3_step(st);
    sqlite3_finalize(st);
    if (rc != SQLITE_DONE) fail("insert topic");
    topics_.emplace(topic, Topic{id, t2, 0});
  }
  void write(const std::string& topic, std::int64_t stamp_ns, std::span<const std::uint8_t> data) override {
    auto it = topics_.find(topic);
    if (it == topics_.end()) throw InvalidArgument("bag writer: topic " + topic + " was not added");
    sqlite3_reset(insert_);
    sqlite3_bind_int64(insert_, 1, it->second.id);
    sqlite3_bind_int64(insert_, 2, stamp_ns);
    sqlite3_bind_blob(insert_, 3, data.data(), static_cast<int>(data.size()), SQLITE_TRANSIENT);
    if (sqlite3_step(insert_) != SQLITE_DONE) fail("insert message");
    ++it->second.count;
    if (count_ == 0 || stamp_ns < start_ns_) start_ns_ = stamp_ns;
    end_ns_ = count_ == 0 ? stamp_ns : std::max(end_ns_, stamp_ns);
    ++count_;
  }
  void close() override {
    if (closed_) return;
    closed_ = true;
    exec("COMMIT;");
    if (dir_.empty()) return;
    // metadata.yaml (rosbag2 version 5 fields that readers look at).
    std::string y = "rosbag2_bagfile_information:\n  version: 5\n  storage_identifier: sqlite3\n";
    y += "  duration:\n    nanoseconds: " + std::to_string(end_ns_ - start_ns_) + "\n";
    y += "  starting_time:\n    nanoseconds_since_epoch: " + std::to_string(start_ns_) + "\n";
    y += "  message_count: " + std::to_string(count_) + "\n  topics_with_message_count:\n";
    for (const auto& [name, t] : topics_)
      y += "    - topic_metadata:\n        name: " + name + "\n        type: " + t.type +
           "\n        serialization_format: cdr\n        offered_qos_profiles: \"\"\n      message_count: " +
           std::to_string(t.count) + "\n";
    y += "  compression_format: \"\"\n  compression_mode: \"\"\n  relative_file_paths:\n    - " +
         db_path_.filename().string() + "\n";
    std::ofstream f(dir_ / "metadata.yaml", std::ios::binary | std::ios::trunc);
    f << y;
    f.close();
    if (!f) throw IoError((dir_ / "metadata.yaml").string() + ": write failed");
  }

 private:
  struct Topic {
    std::int64_t id;
    std::string type;
    std::size_t count;
  };
  [[noreturn]] void fail(const std::string& what) {
    throw IoError(db_path_.string() + ": " + what + ": " + (db_ ? sqlite3_errmsg(db_) : "out of memory"));
  }
  void exec(const char* sql) {
    char* err = nullptr;
    if (sqlite3_exec(db_, sql, nullptr, nullptr, &err) != SQLITE_OK) {
      const std::string e = err ? err : "?";
      sqlite3_free(err);
      throw IoError(db_path_.string() + ": " + e);
    }
  }
  fs::path dir_, db_path_;
  sqlite3* db_ = nullptr;
  sqlite3_stmt* insert_ = nullptr;
  std::map<std::string, Topic> topics_;
  std::size_t count_ = 0;
  std::int64_t start_ns_ = 0, end_ns_ = 0;
  bool closed_ = false;
};

std::int64_t bag_writer_ns(double s) { return static_cast<std::int64_t>(std::llround(s * 1e9)); }

}  // namespace

BagWriteFormat bag_write_format_for(const fs::path& path) {
  const std::string ext = path.extension().string();
  if (ext == ".bag") return BagWriteFormat::kRos1;
  if (ext == ".mcap") return BagWriteFormat::kMcap;
  if (ext == ".db3" || ext.empty()) return BagWriteFormat::kRos2Sqlite;
  throw InvalidArgument(path.string() + ": a bag to write is .bag (ROS 1), .mcap, .db3 or a directory (rosbag2 sqlite3)");
}

std::unique_ptr<BagWriter> BagWriter::open(const fs::path& path) {
  switch (bag_write_format_for(path)) {
    case BagWriteFormat::kRos1: return std::make_unique<Ros1BagWriter>(path);
    case BagWriteFormat::kMcap: return std::make_unique<McapBagWriter>(path);
    case BagWriteFormat::kRos2Sqlite: return std::make_unique<SqliteBagWriter>(path);
  }
  throw InvalidArgument("bag writer: unknown format");
}

std::vector<std::uint8_t> encode_laser_scan(const DecodedLaserScan& m, MessageEncoding e) {
  require_writable_encoding(e);
  BagMsgOut o(e);
  o.header(m.header, 0);
  for (float v : {m.angle_min, m.angle_max, m.angle_increment, m.time_increment, m.scan_time, m.range_min, m.range_max})
    o.put<float>(v);
  o.seq(m.ranges);
  o.seq(std::vector<float>{});  // intensities
  return o.take();
}

std::vector<std::uint8_t> encode_joint_state(const DecodedJointState& m, MessageEncoding e) {
  require_writable_encoding(e);
  if (m.name.size() != m.position.size()) throw InvalidArgument("JointState: as many positions as names");
  BagMsgOut o(e);
  o.header(m.header, 0);
  o.put<std::uint32_t>(static_cast<std::uint32_t>(m.name.size()));
  for (const std::string& n : m.name) o.str(n);
  o.seq(m.position);
  o.seq(std::vector<double>{});  // velocity
  o.seq(std::vector<double>{});  // effort
  return o.take();
}

std::vector<std::uint8_t> encode_odometry(const DecodedOdometry& m, MessageEncoding e) {
  require_writable_encoding(e);
  BagMsgOut o(e);
  o.header(m.header, 0);
  o.str(m.child_frame_id);
  const Eigen::Vector3d t = m.T_frame_child.translation();
  const Eigen::Quaterniond q(m.T_frame_child.rotation());
  for (double v : {t.x(), t.y(), t.z(), q.x(), q.y(), q.z(), q.w()}) o.put<double>(v);
  for (int i = 0; i < 36; ++i) o.put<double>(0.0);      // pose covariance
  for (int i = 0; i < 6 + 36; ++i) o.put<double>(0.0);  // twist + its covariance
  return o.take();
}

std::vector<std::uint8_t> encode_tf_message(const std::vector<DecodedTransform>& m, MessageEncoding e) {
  require_writable_encoding(e);
  BagMsgOut o(e);
  o.put<std::uint32_t>(static_cast<std::uint32_t>(m.size()));
  for (const DecodedTransform& t : m) {
    o.header(t.header, 0);
    o.str(t.child_frame_id);
    const Eigen::Vector3d x = t.T_parent_child.translation();
    const Eigen::Quaterniond q(t.T_parent_child.rotation());
    for (double v : {x.x(), x.y(), x.z(), q.x(), q.y(), q.z(), q.w()}) o.put<double>(v);
  }
  return o.take();
}

void NoddingBagParams::validate() const {
  for (const std::string* s :
       {&scan_topic, &joint_topic, &odom_topic, &tilt_joint, &laser_frame, &odom_frame, &base_frame, &tilt_frame})
    if (s->empty()) throw InvalidArgument("NoddingBagParams: topics, joint and frames must not be empty");
  if (scan_topic == joint_topic || scan_topic == odom_topic || joint_topic == odom_topic)
    throw InvalidArgument("NoddingBagParams: the three topics must differ");
  require_in_range("clock_offset_s", clock_offset_s, 0.0, 4e9);
}

BagWriteResult write_nodding_bag(const fs::path& path, std::span<const RawStop> stops, const NoddingBagParams& p) {
  p.validate();
  std::unique_ptr<BagWriter> w = BagWriter::open(path);
  const MessageEncoding enc = w->encoding();
  w->add_topic(p.scan_topic, kLaserScanType);
  const std::string tilt_topic = p.tilt_as_tf ? std::string("/tf") : p.joint_topic;
  w->add_topic(tilt_topic, p.tilt_as_tf ? kTfMessageType : kJointStateType);
  w->add_topic(p.odom_topic, kOdometryType);
  BagWriteResult res;
  for (const RawStop& s : stops) {
    if (s.scans.empty()) continue;
    const std::int64_t t_odom = bag_writer_ns(p.clock_offset_s + s.scans.front().stamp);
    DecodedOdometry odo;
    odo.header = RosHeader{t_odom, p.odom_frame};
    odo.child_frame_id = p.base_frame;
    odo.T_frame_child = T_odom_robot(s);
    const auto od = encode_odometry(odo, enc);
    w->write(p.odom_topic, t_odom, od);
    ++res.messages;
    // Tilt readings and 2D scans in time order, as a recorder receives them
    // (a reading before a scan of the same stamp).
    std::size_t i = 0, j = 0;
    while (i < s.tilt.size() || j < s.scans.size()) {
      const bool tilt = j >= s.scans.size() || (i < s.tilt.size() && s.tilt[i].stamp <= s.scans[j].stamp);
      if (tilt) {
        const std::int64_t t = bag_writer_ns(p.clock_offset_s + s.tilt[i].stamp);
        std::vector<std::uint8_t> d;
        if (p.tilt_as_tf) {
          DecodedTransform tf;
          tf.header = RosHeader{t, p.base_frame};
          tf.child_frame_id = p.tilt_frame;
          Transform Ry = Transform::Identity();
          Ry.linear() = Eigen::AngleAxisd(s.tilt[i].angle, Eigen::Vector3d::UnitY()).toRotationMatrix();
          tf.T_parent_child = to_transform(s.mount.tilt_in_robot) * Ry;
          d = encode_tf_message({tf}, enc);
        } else {
          DecodedJointState js;
          js.header = RosHeader{t, ""};
          js.name = {p.tilt_joint};
          js.position = {s.tilt[i].angle};
          d = encode_joint_state(js, enc);
        }
        w->write(tilt_topic, t, d);
        ++i;
      } else {
        const Scan2D& sc = s.scans[j];
        const ScanGeometry& g = s.geometry;
        const std::int64_t t = bag_writer_ns(p.clock_offset_s + sc.stamp);
        DecodedLaserScan ls;
        ls.header = RosHeader{t, p.laser_frame};
        ls.angle_min = static_cast<float>(g.angle_min);
        ls.angle_increment = static_cast<float>(g.angle_increment);
        const double beams = static_cast<double>(sc.ranges.size());
        ls.angle_max = static_cast<float>(g.angle_min + g.angle_increment * std::max(beams - 1.0, 0.0));
        ls.time_increment = static_cast<float>(g.time_increment);
        ls.scan_time = static_cast<float>(g.time_increment * beams);
        ls.range_min = static_cast<float>(g.range_min);
        ls.range_max = static_cast<float>(g.range_max);
        ls.ranges = sc.ranges;
        const auto d = encode_laser_scan(ls, enc);
        w->write(p.scan_topic, t, d);
        ++j;
      }
      ++res.messages;
    }
  }
  w->close();
  res.files.push_back(path);
  return res;
}

}  // namespace rescuemap
