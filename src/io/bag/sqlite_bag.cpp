// ROS 2 bags in the sqlite3 storage (rosbag2_storage_default_plugins): a
// directory with metadata.yaml and one or more .db3 files, each with
//   topics(id, name, type, serialization_format, offered_qos_profiles)
//   messages(id, topic_id, timestamp, data)
// and CDR-serialised messages. rosbag2 plays messages in timestamp order, so do we.
// Files compressed by rosbag2 (compression_mode FILE/MESSAGE) are refused by name.

#include <sqlite3.h>
#include <yaml-cpp/yaml.h>

#include <filesystem>
#include <map>

#include "bag_bytes.hpp"
#include "rescuemap/io/bag/bag_reader.hpp"

namespace rescuemap {

namespace {

namespace fs = std::filesystem;

struct SqliteDb {
  sqlite3* db = nullptr;
  ~SqliteDb() { sqlite3_close(db); }
};
struct SqliteStmt {
  sqlite3_stmt* st = nullptr;
  ~SqliteStmt() { sqlite3_finalize(st); }
};

class SqliteBagReader final : public BagReader {
 public:
  SqliteBagReader(std::string name, std::vector<std::string> files) : BagReader(std::move(name)), files_(std::move(files)) {
    for (const std::string& f : files_) load_topics(f);
  }
  BagFormat format() const override { return BagFormat::kRos2Sqlite; }

  std::vector<const BagConnection*> connections() const override {
    std::vector<const BagConnection*> v;
    for (const auto& [key, c] : conns_) v.push_back(&c);
    return v;
  }

  void read(const Visitor& visit) override {
    std::size_t index = 0;
    for (std::size_t fi = 0; fi < files_.size(); ++fi) {
      const std::string& f = files_[fi];
      SqliteDb db;
      open_db(f, db);
      SqliteStmt st;
      if (sqlite3_prepare_v2(db.db, "SELECT id, topic_id, timestamp, data FROM messages ORDER BY timestamp, id", -1,
                             &st.st, nullptr) != SQLITE_OK)
        throw ParseError(f, ParseError::Where::kNone, 0, std::string("no messages table: ") + sqlite3_errmsg(db.db));
      int rc;
      while ((rc = sqlite3_step(st.st)) == SQLITE_ROW) {
        const std::int64_t row = sqlite3_column_int64(st.st, 0);
        const std::int64_t topic_id = sqlite3_column_int64(st.st, 1);
        auto it = conns_.find({fi, topic_id});
        if (it == conns_.end())
          throw ParseError(f, ParseError::Where::kNone, 0,
                           "message row " + std::to_string(row) + " names topic id " + std::to_string(topic_id) +
                               ", which is not in the topics table");
        BagMessageView m;
        m.connection = &it->second;
        m.stamp_ns = sqlite3_column_int64(st.st, 2);
        m.index = index++;
        m.offset = static_cast<std::uint64_t>(row);
        m.offset_is_row = true;
        const void* p = sqlite3_column_blob(st.st, 3);
        const int n = sqlite3_column_bytes(st.st, 3);
        m.data = std::span<const std::uint8_t>(static_cast<const std::uint8_t*>(p), p ? static_cast<std::size_t>(n) : 0);
        if (!visit(m)) return;
      }
      if (rc != SQLITE_DONE)
        throw ParseError(f, ParseError::Where::kNone, 0, std::string("reading messages failed: ") + sqlite3_errmsg(db.db));
    }
  }

 protected:
  std::string format_detail() const override {
    return "ROS 2 sqlite3 bag, " + std::to_string(files_.size()) + " .db3 file" + (files_.size() == 1 ? "" : "s");
  }

 private:
  static void open_db(const std::string& f, SqliteDb& db) {
    if (sqlite3_open_v2(f.c_str(), &db.db, SQLITE_OPEN_READONLY, nullptr) != SQLITE_OK)
      throw ParseError(f, ParseError::Where::kNone, 0,
                       std::string("cannot open as sqlite3: ") + (db.db ? sqlite3_errmsg(db.db) : "out of memory"));
  }

  void load_topics(const std::string& f) {
    const std::size_t fi = static_cast<std::size_t>(&f - files_.data());
    SqliteDb db;
    open_db(f, db);
    SqliteStmt st;
    if (sqlite3_prepare_v2(db.db, "SELECT id, name, type, serialization_format FROM topics", -1, &st.st, nullptr) !=
        SQLITE_OK)
      throw ParseError(f, ParseError::Where::kNone, 0,
                       std::string("not a rosbag2 sqlite3 file (no topics table): ") + sqlite3_errmsg(db.db));
    int rc;
    auto text = [&](int col) {
      const unsigned char* t = sqlite3_column_text(st.st, col);
      return t ? std::string(reinterpret_cast<const char*>(t)) : std::string();
    };
    while ((rc = sqlite3_step(st.st)) == SQLITE_ROW) {
      BagConnection c;
      const std::int64_t id = sqlite3_column_int64(st.st, 0);
      c.id = static_cast<std::uint32_t>(id);
      c.topic = text(1);
      c.type = bag_detail::normalise_type(text(2));
      c.encoding_name = text(3);
      c.encoding = c.encoding_name == "cdr" ? MessageEncoding::kCdr : MessageEncoding::kOther;
      conns_.emplace(std::make_pair(fi, id), std::move(c));
    }
    if (rc != SQLITE_DONE)
      throw ParseError(f, ParseError::Where::kNone, 0, std::string("reading topics failed: ") + sqlite3_errmsg(db.db));
  }

  std::vector<std::string> files_;
  std::map<std::pair<std::size_t, std::int64_t>, BagConnection> conns_;
};

}  // namespace

namespace bag_detail {

std::unique_ptr<BagReader> open_sqlite_bag(const fs::path& path) {
  // A directory (or a .db3 beside its metadata.yaml): the files metadata.yaml lists.
  const fs::path dir = fs::is_directory(path) ? path : path.parent_path();
  const fs::path meta = dir / "metadata.yaml";
  std::vector<std::string> files;
  if (fs::exists(meta)) {
    YAML::Node info;
    try {
      info = YAML::LoadFile(meta.string())["rosbag2_bagfile_information"];
    } catch (const YAML::Exception& e) {
      throw ParseError(meta.string(), ParseError::Where::kLine, static_cast<std::size_t>(e.mark.line + 1), e.msg);
    }
    if (!info) throw ParseError(meta.string(), ParseError::Where::kNone, 0, "no rosbag2_bagfile_information");
    try {
      const std::string storage = info["storage_identifier"] ? info["storage_identifier"].as<std::string>() : "";
      if (!storage.empty() && storage != "sqlite3")
        throw ParseError(meta.string(), ParseError::Where::kNone, 0,
                         "storage '" + storage + "' (only sqlite3 here; an mcap bag directory: pass its .mcap file)");
      const std::string comp = info["compression_format"] ? info["compression_format"].as<std::string>() : "";
      if (!comp.empty())
        throw ParseError(meta.string(), ParseError::Where::kNone, 0,
                         "rosbag2 " + comp + " compression is not supported: decompress with 'ros2 bag convert'");
      if (fs::is_directory(path) && info["relative_file_paths"])
        for (const auto& n : info["relative_file_paths"]) files.push_back((dir / n.as<std::string>()).string());
    } catch (const YAML::Exception& e) {
      throw ParseError(meta.string(), ParseError::Where::kLine, static_cast<std::size_t>(e.mark.line + 1), e.msg);
    }
  }
  if (!fs::is_directory(path)) files = {path.string()};
  if (files.empty()) throw ParseError(path.string(), ParseError::Where::kNone, 0, "ROS 2 bag directory lists no .db3 files");
  for (const std::string& f : files)
    if (!fs::is_regular_file(f)) throw ParseError(f, ParseError::Where::kNone, 0, "listed in metadata.yaml but missing");
  return std::make_unique<SqliteBagReader>(path.string(), std::move(files));
}

}  // namespace bag_detail

}  // namespace rescuemap
