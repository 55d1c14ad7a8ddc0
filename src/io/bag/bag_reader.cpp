// Opening a bag by its content, and what all readers share.

#include "rescuemap/io/bag/bag_reader.hpp"

#include <algorithm>
#include <fstream>
#include <map>

#include "bag_bytes.hpp"

namespace rescuemap {

namespace bag_detail {
std::unique_ptr<BagReader> open_ros1_file(const std::string& path);
std::unique_ptr<BagReader> open_mcap_file(const std::string& path);
std::unique_ptr<BagReader> open_sqlite_bag(const std::filesystem::path& path);
}  // namespace bag_detail

namespace fs = std::filesystem;

const char* bag_format_name(BagFormat f) {
  switch (f) {
    case BagFormat::kRos1: return "ros1";
    case BagFormat::kRos2Sqlite: return "ros2-sqlite3";
    case BagFormat::kMcap: return "mcap";
  }
  return "?";
}

std::string describe_message(const std::string& file, const BagMessageView& m) {
  std::string s = file + ": topic " + (m.connection ? m.connection->topic : std::string("?")) + ", message " +
                  std::to_string(m.index);
  if (m.offset_is_row)
    s += " (row " + std::to_string(m.offset) + ")";
  else if (m.in_chunk)
    s += " (chunk at byte " + std::to_string(m.chunk_offset) + ", record at " + std::to_string(m.offset) + " in it)";
  else
    s += " (record at byte " + std::to_string(m.offset) + ")";
  return s;
}

BagSummary BagReader::summarize() {
  BagSummary s;
  s.format = format();
  std::map<std::string, TopicSummary> by_topic;
  bool any = false;
  read([&](const BagMessageView& m) {
    TopicSummary& t = by_topic[m.connection->topic];
    if (t.count == 0) {
      t.topic = m.connection->topic;
      t.type = m.connection->type;
      t.encoding = m.connection->encoding_name;
      t.first_ns = t.last_ns = m.stamp_ns;
    }
    ++t.count;
    t.first_ns = std::min(t.first_ns, m.stamp_ns);
    t.last_ns = std::max(t.last_ns, m.stamp_ns);
    if (!any) s.start_ns = s.end_ns = m.stamp_ns;
    any = true;
    s.start_ns = std::min(s.start_ns, m.stamp_ns);
    s.end_ns = std::max(s.end_ns, m.stamp_ns);
    ++s.messages;
    return true;
  });
  // Topics without messages are listed too.
  for (const BagConnection* c : connections())
    if (!by_topic.count(c->topic)) by_topic[c->topic] = TopicSummary{c->topic, c->type, c->encoding_name, 0, 0, 0};
  for (auto& [k, t] : by_topic) s.topics.push_back(std::move(t));
  s.detail = format_detail();
  return s;
}

namespace {
std::string head_bytes(const fs::path& p, std::size_t n) {
  std::ifstream in(p, std::ios::binary);
  std::string s(n, '\0');
  in.read(s.data(), static_cast<std::streamsize>(n));
  s.resize(static_cast<std::size_t>(in.gcount()));
  return s;
}
constexpr std::string_view kSqliteMagic{"SQLite format 3\0", 16};
}  // namespace

bool is_bag_path(const fs::path& path) {
  std::error_code ec;
  if (fs::is_directory(path, ec)) return fs::exists(path / "metadata.yaml", ec);
  const std::string ext = path.extension().string();
  if (ext == ".bag" || ext == ".mcap" || ext == ".db3") return true;
  if (!fs::is_regular_file(path, ec)) return false;
  const std::string h = head_bytes(path, 16);
  return h.starts_with("#ROSBAG V") || h.starts_with("\x89MCAP") || h == kSqliteMagic;
}

std::unique_ptr<BagReader> open_bag(const fs::path& path) {
  std::error_code ec;
  if (fs::is_directory(path, ec)) {
    if (!fs::exists(path / "metadata.yaml"))
      throw ParseError(path.string(), ParseError::Where::kNone, 0, "a directory without metadata.yaml is not a ROS 2 bag");
    // An mcap bag directory: its single .mcap file.
    for (const auto& e : fs::directory_iterator(path))
      if (e.path().extension() == ".mcap") return bag_detail::open_mcap_file(e.path().string());
    return bag_detail::open_sqlite_bag(path);
  }
  if (!fs::exists(path, ec)) throw ParseError(path.string(), ParseError::Where::kNone, 0, "no such file");
  const std::string h = head_bytes(path, 16);
  if (h.starts_with("#ROSBAG V")) return bag_detail::open_ros1_file(path.string());
  if (h.starts_with("\x89MCAP")) return bag_detail::open_mcap_file(path.string());
  if (h == kSqliteMagic) return bag_detail::open_sqlite_bag(path);
  throw ParseError(path.string(), ParseError::Where::kByte, 0,
                   "not a ROS 1 bag, MCAP or rosbag2 sqlite3 file (unknown magic bytes)");
}

}  // namespace rescuemap
