#pragma once
// Test-side writers of ROS messages, independent of src/io/bag: ROS 1
// serialisation and CDR (little- or big-endian, XCDR1 alignment from the end of
// the encapsulation header), the rosbag2 sqlite3 schema, and a minimal
// uncompressed MCAP/ROS 1 byte builder for the bad-input tests. Written from
// the specs, not from the readers.

#include <sqlite3.h>

#include <array>
#include <bit>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

namespace rescuemap::testing {

class RosSerializer {
 public:
  enum class Kind { kRos1, kCdrLe, kCdrBe };
  explicit RosSerializer(Kind k) : kind_(k) {
    if (k != Kind::kRos1) {
      out_ = {0, k == Kind::kCdrLe ? '\1' : '\0', 0, 0};
      origin_ = 4;
    }
  }
  template <typename T>
  void put(T v) {
    align(sizeof(T));
    char b[sizeof(T)];
    std::memcpy(b, &v, sizeof(T));
    if (kind_ == Kind::kCdrBe)
      for (std::size_t i = 0; i < sizeof(T) / 2; ++i) std::swap(b[i], b[sizeof(T) - 1 - i]);
    out_.append(b, sizeof(T));
  }
  void str(const std::string& s) {
    put<std::uint32_t>(static_cast<std::uint32_t>(s.size() + (cdr() ? 1 : 0)));
    out_ += s;
    if (cdr()) out_.push_back('\0');
  }
  void header(std::int64_t stamp_ns, const std::string& frame, std::uint32_t seq = 0) {
    if (!cdr()) put<std::uint32_t>(seq);
    if (cdr()) put<std::int32_t>(static_cast<std::int32_t>(stamp_ns / 1000000000));
    else put<std::uint32_t>(static_cast<std::uint32_t>(stamp_ns / 1000000000));
    put<std::uint32_t>(static_cast<std::uint32_t>(stamp_ns % 1000000000));
    str(frame);
  }
  void pose(const double t[3], const double q[4]) {  // q = x y z w
    for (int i = 0; i < 3; ++i) put<double>(t[i]);
    for (int i = 0; i < 4; ++i) put<double>(q[i]);
  }
  void raw(const std::string& bytes) { out_ += bytes; }
  bool cdr() const { return kind_ != Kind::kRos1; }
  bool big() const { return kind_ == Kind::kCdrBe; }
  std::string& bytes() { return out_; }

 private:
  void align(std::size_t n) {
    if (!cdr()) return;
    while ((out_.size() - origin_) % n) out_.push_back('\0');
  }
  Kind kind_;
  std::string out_;
  std::size_t origin_ = 0;
};

// sensor_msgs/PointCloud2 with float32 or float64 x y z (+ float32 intensity) in the given byte order.
struct CloudSpec {
  std::vector<std::array<double, 3>> points;
  bool f64 = false;
  bool big_endian = false;  // of the point data (is_bigendian)
  std::uint32_t pad = 0;    // extra bytes per point (point_step beyond the fields)
  std::uint32_t height = 1;
};

inline std::string point_cloud2(RosSerializer::Kind kind, std::int64_t stamp_ns, const std::string& frame,
                                const CloudSpec& c) {
  RosSerializer s(kind);
  s.header(stamp_ns, frame);
  const std::uint32_t n = static_cast<std::uint32_t>(c.points.size());
  const std::uint32_t width = n / c.height;
  s.put<std::uint32_t>(c.height);
  s.put<std::uint32_t>(width);
  const std::uint32_t fs = c.f64 ? 8 : 4;
  s.put<std::uint32_t>(4);
  const char* names[4] = {"x", "y", "z", "intensity"};
  for (std::uint32_t i = 0; i < 4; ++i) {
    s.str(names[i]);
    s.put<std::uint32_t>(i < 3 ? i * fs : 3 * fs);
    s.put<std::uint8_t>(i < 3 ? (c.f64 ? 8 : 7) : 7);
    s.put<std::uint32_t>(1);
  }
  const std::uint32_t step = 3 * fs + 4 + c.pad;
  s.put<std::uint8_t>(c.big_endian ? 1 : 0);
  s.put<std::uint32_t>(step);
  s.put<std::uint32_t>(step * width);
  std::string data;
  auto put_be = [&](const void* p, std::size_t k) {
    char b[8];
    std::memcpy(b, p, k);
    if (c.big_endian)
      for (std::size_t i = 0; i < k / 2; ++i) std::swap(b[i], b[k - 1 - i]);
    data.append(b, k);
  };
  for (std::uint32_t i = 0; i < width * c.height; ++i) {
    for (int a = 0; a < 3; ++a) {
      if (c.f64) {
        const double v = c.points[i][a];
        put_be(&v, 8);
      } else {
        const float v = static_cast<float>(c.points[i][a]);
        put_be(&v, 4);
      }
    }
    const float inten = static_cast<float>(i);
    put_be(&inten, 4);
    data.append(c.pad, '\x7f');
  }
  s.put<std::uint32_t>(static_cast<std::uint32_t>(data.size()));
  s.raw(data);
  s.put<std::uint8_t>(1);
  return s.bytes();
}

inline std::string odometry(RosSerializer::Kind kind, std::int64_t stamp_ns, const std::string& frame,
                            const std::string& child, const double t[3], const double q[4]) {
  RosSerializer s(kind);
  s.header(stamp_ns, frame);
  s.str(child);
  s.pose(t, q);
  for (int i = 0; i < 36 + 6 + 36; ++i) s.put<double>(0.0);
  return s.bytes();
}

struct TfSpec {
  std::int64_t stamp_ns;
  std::string parent, child;
  double t[3];
  double q[4];
};
inline std::string tf_message(RosSerializer::Kind kind, const std::vector<TfSpec>& tfs) {
  RosSerializer s(kind);
  s.put<std::uint32_t>(static_cast<std::uint32_t>(tfs.size()));
  for (const TfSpec& t : tfs) {
    s.header(t.stamp_ns, t.parent);
    s.str(t.child);
    s.pose(t.t, t.q);
  }
  return s.bytes();
}

// A rosbag2 sqlite3 file with the Foxy..Humble schema.
struct Db3Message {
  int topic_id;
  std::int64_t stamp_ns;
  std::string data;
};
struct Db3Topic {
  int id;
  std::string name, type;
};
inline void write_db3(const std::filesystem::path& path, const std::vector<Db3Topic>& topics,
                      const std::vector<Db3Message>& msgs) {
  std::filesystem::remove(path);
  sqlite3* db = nullptr;
  if (sqlite3_open(path.c_str(), &db) != SQLITE_OK) throw std::runtime_error("sqlite open");
  auto exec = [&](const std::string& sql) {
    char* err = nullptr;
    if (sqlite3_exec(db, sql.c_str(), nullptr, nullptr, &err) != SQLITE_OK) {
      std::string e = err ? err : "?";
      sqlite3_free(err);
      throw std::runtime_error(e);
    }
  };
  exec("CREATE TABLE schema(schema_version INTEGER PRIMARY KEY, ros_distro TEXT NOT NULL);"
       "INSERT INTO schema VALUES(3, 'humble');"
       "CREATE TABLE metadata(id INTEGER PRIMARY KEY, metadata_version INTEGER NOT NULL, metadata TEXT NOT NULL);"
       "CREATE TABLE topics(id INTEGER PRIMARY KEY, name TEXT NOT NULL, type TEXT NOT NULL, "
       "serialization_format TEXT NOT NULL, offered_qos_profiles TEXT NOT NULL);"
       "CREATE TABLE messages(id INTEGER PRIMARY KEY, topic_id INTEGER NOT NULL, timestamp INTEGER NOT NULL, "
       "data BLOB NOT NULL);"
       "CREATE INDEX timestamp_idx ON messages (timestamp ASC);");
  for (const Db3Topic& t : topics)
    exec("INSERT INTO topics VALUES(" + std::to_string(t.id) + ", '" + t.name + "', '" + t.type + "', 'cdr', '');");
  sqlite3_stmt* st = nullptr;
  sqlite3_prepare_v2(db, "INSERT INTO messages(topic_id, timestamp, data) VALUES(?, ?, ?)", -1, &st, nullptr);
  exec("BEGIN");
  for (const Db3Message& m : msgs) {
    sqlite3_bind_int(st, 1, m.topic_id);
    sqlite3_bind_int64(st, 2, m.stamp_ns);
    sqlite3_bind_blob(st, 3, m.data.data(), static_cast<int>(m.data.size()), SQLITE_TRANSIENT);
    sqlite3_step(st);
    sqlite3_reset(st);
  }
  exec("COMMIT");
  sqlite3_finalize(st);
  sqlite3_close(db);
}

}  // namespace rescuemap::testing
