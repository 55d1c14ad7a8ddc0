// ROS 1 bag format 2.0 (wiki.ros.org/Bags/Format/2.0): "#ROSBAG V2.0\n", then
// records of  header_len:u32 header data_len:u32 data,  where the header is a
// list of  field_len:u32 "name=value"  and op (1 byte) names the record kind.
// We read the file front to back (bag header, chunks, index records) instead of
// jumping through the index at the end: a bag whose recorder died has no index
// but its chunks are intact, and one pass is what mapping needs anyway.

#include <map>
#include <optional>

#include "bag_bytes.hpp"
#include "rescuemap/io/bag/bag_reader.hpp"

namespace rescuemap {

namespace {

using bag_detail::Bytes;
using bag_detail::Cursor;

constexpr std::string_view kRos1Magic = "#ROSBAG V2.0\n";

enum Ros1Op : std::uint8_t {
  kOpMessageData = 0x02,
  kOpBagHeader = 0x03,
  kOpIndexData = 0x04,
  kOpChunk = 0x05,
  kOpChunkInfo = 0x06,
  kOpConnection = 0x07,
};

// A record header's fields, values as raw bytes.
struct Ros1Fields {
  std::map<std::string, std::string_view, std::less<>> f;
  std::optional<std::string_view> get(std::string_view k) const {
    auto it = f.find(k);
    if (it == f.end()) return std::nullopt;
    return it->second;
  }
};

Ros1Fields parse_ros1_fields(Bytes header, const std::string& file, std::uint64_t base, const char* what) {
  Ros1Fields out;
  Cursor c(header, file, base, what);
  while (!c.done()) {
    const std::uint32_t n = c.get<std::uint32_t>("header field length");
    const std::string_view field = c.take_string(n, "header field");
    const auto eq = field.find('=');
    if (eq == std::string_view::npos) c.fail("header field without '='");
    out.f.emplace(std::string(field.substr(0, eq)), field.substr(eq + 1));
  }
  return out;
}

template <typename T>
T ros1_field(const Ros1Fields& h, std::string_view name, const std::string& file, std::uint64_t offset) {
  auto v = h.get(name);
  if (!v) bag_detail::fail_at(file, offset, "record lacks the '" + std::string(name) + "' field");
  if (v->size() != sizeof(T))
    bag_detail::fail_at(file, offset, "record field '" + std::string(name) + "' has " + std::to_string(v->size()) +
                                          " bytes, expected " + std::to_string(sizeof(T)));
  T x;
  std::memcpy(&x, v->data(), sizeof(T));
  return x;
}

class Ros1BagReader final : public BagReader {
 public:
  Ros1BagReader(bag_detail::FileBytes bytes, std::string name) : BagReader(std::move(name)), bytes_(std::move(bytes)) {
    const Bytes b = bytes_.bytes;
    if (b.size() < kRos1Magic.size() ||
        std::string_view(reinterpret_cast<const char*>(b.data()), kRos1Magic.size()) != kRos1Magic) {
      const std::string_view head(reinterpret_cast<const char*>(b.data()), std::min<std::size_t>(b.size(), 13));
      if (head.starts_with("#ROSBAG V"))
        bag_detail::fail_at(file_, 0, "ROS bag version " + std::string(head.substr(9, 3)) +
                                          " is not supported (only 2.0; convert with 'rosbag fix')");
      bag_detail::fail_at(file_, 0, "not a ROS 1 bag (no '#ROSBAG V2.0' magic)");
    }
  }
  BagFormat format() const override { return BagFormat::kRos1; }

  std::vector<const BagConnection*> connections() const override {
    std::vector<const BagConnection*> v;
    for (const auto& [id, c] : conns_) v.push_back(&c);
    return v;
  }

  void read(const Visitor& visit) override {
    chunks_by_compression_.clear();
    std::size_t index = 0;
    const Bytes all = bytes_.bytes;
    Cursor c(all.subspan(kRos1Magic.size()), file_, kRos1Magic.size(), "ROS 1 record");
    bool seen_header = false;
    while (!c.done()) {
      const std::uint64_t rec_off = c.offset();
      Ros1Record r = next_record(c);
      const std::uint8_t op = op_of(r, rec_off);
      if (!seen_header && op != kOpBagHeader) bag_detail::fail_at(file_, rec_off, "first record is not the bag header");
      switch (op) {
        case kOpBagHeader:
          if (seen_header) bag_detail::fail_at(file_, rec_off, "second bag header record");
          seen_header = true;
          break;
        case kOpChunk: {
          const std::string_view comp = r.h.get("compression").value_or("");
          const std::uint32_t size = ros1_field<std::uint32_t>(r.h, "size", file_, rec_off);
          ++chunks_by_compression_[std::string(comp)];
          std::vector<std::uint8_t> owned;
          Bytes inner = r.data;
          if (comp == "none") {
            if (size != r.data.size())
              bag_detail::fail_at(file_, rec_off, "uncompressed chunk of " + std::to_string(r.data.size()) +
                                                      " bytes claims size " + std::to_string(size));
          } else if (comp == "bz2" || comp == "lz4") {
            owned = bag_detail::decompress(comp, r.data, size, file_, rec_off);
            inner = Bytes(owned.data(), owned.size());
          } else {
            bag_detail::fail_at(file_, rec_off, "unknown chunk compression '" + std::string(comp) +
                                                    "' (ROS 1 bags use none, bz2 or lz4)");
          }
          if (!read_chunk(inner, rec_off, visit, index)) return;
          break;
        }
        case kOpConnection:
          add_connection(r, rec_off);
          break;
        case kOpMessageData:
          // Messages outside chunks are not written by rosbag 2.0, but the format allows them.
          if (!deliver(r, rec_off, rec_off, false, 0, visit, index)) return;
          break;
        case kOpIndexData:
        case kOpChunkInfo:
          break;  // the index: not needed for a front-to-back pass
        default:
          bag_detail::fail_at(file_, rec_off, "unknown record op 0x" + hex(op));
      }
    }
    if (!seen_header) bag_detail::fail_at(file_, kRos1Magic.size(), "no bag header record (file ends after the magic)");
  }

 protected:
  std::string format_detail() const override {
    std::string s = "ROS 1 bag 2.0, chunks:";
    for (const auto& [k, n] : chunks_by_compression_) s += " " + k + " " + std::to_string(n);
    return s;
  }

 private:
  struct Ros1Record {
    Ros1Fields h;
    Bytes data;
  };

  static std::string hex(unsigned v) {
    const char* d = "0123456789abcdef";
    return {d[(v >> 4) & 15], d[v & 15]};
  }

  Ros1Record next_record(Cursor& c) {
    const std::uint64_t off = c.offset();
    const std::uint32_t hlen = c.get<std::uint32_t>("record header length");
    const Bytes header = c.take(hlen, "record header");
    Ros1Record r;
    r.h = parse_ros1_fields(header, file_, off + 4, "ROS 1 record header");
    const std::uint32_t dlen = c.get<std::uint32_t>("record data length");
    r.data = c.take(dlen, "record data");
    return r;
  }

  std::uint8_t op_of(const Ros1Record& r, std::uint64_t off) const { return ros1_field<std::uint8_t>(r.h, "op", file_, off); }

  void add_connection(const Ros1Record& r, std::uint64_t off) {
    const std::uint32_t id = ros1_field<std::uint32_t>(r.h, "conn", file_, off);
    if (conns_.count(id)) return;  // connections repeat in the index section
    const Ros1Fields d = parse_ros1_fields(r.data, file_, off, "ROS 1 connection header");
    BagConnection c;
    c.id = id;
    c.topic = std::string(r.h.get("topic").value_or(d.get("topic").value_or("")));
    const auto type = d.get("type");
    if (!type) bag_detail::fail_at(file_, off, "connection " + std::to_string(id) + " (" + c.topic + ") has no type");
    c.type = bag_detail::normalise_type(*type);
    c.md5sum = std::string(d.get("md5sum").value_or(""));
    c.definition = std::string(d.get("message_definition").value_or(""));
    c.encoding = MessageEncoding::kRos1;
    c.encoding_name = "ros1";
    conns_.emplace(id, std::move(c));
  }

  bool deliver(const Ros1Record& r, std::uint64_t off, std::uint64_t err_off, bool in_chunk, std::uint64_t chunk_off,
               const Visitor& visit, std::size_t& index) {
    const std::uint32_t id = ros1_field<std::uint32_t>(r.h, "conn", file_, err_off);
    const std::uint64_t t = ros1_field<std::uint64_t>(r.h, "time", file_, err_off);
    auto it = conns_.find(id);
    if (it == conns_.end())
      bag_detail::fail_at(file_, err_off, "message on connection " + std::to_string(id) + " before its connection record");
    const std::uint32_t sec = static_cast<std::uint32_t>(t & 0xffffffffu), nsec = static_cast<std::uint32_t>(t >> 32);
    if (nsec >= 1000000000u) bag_detail::fail_at(file_, err_off, "message time has nsec = " + std::to_string(nsec));
    BagMessageView m;
    m.connection = &it->second;
    m.stamp_ns = static_cast<std::int64_t>(sec) * 1000000000 + nsec;
    m.index = index++;
    m.offset = off;
    m.in_chunk = in_chunk;
    m.chunk_offset = chunk_off;
    m.data = r.data;
    return visit(m);
  }

  bool read_chunk(Bytes inner, std::uint64_t chunk_off, const Visitor& visit, std::size_t& index) {
    // Offsets inside a compressed chunk are not file offsets; errors name the chunk's
    // file offset and the offset inside its uncompressed data.
    const std::string where = file_ + " (chunk at byte " + std::to_string(chunk_off) + ")";
    Cursor c(inner, where, 0, "ROS 1 chunk record");
    while (!c.done()) {
      const std::uint64_t off = c.offset();
      Ros1Record r = next_record(c);
      const std::uint8_t op = ros1_field<std::uint8_t>(r.h, "op", where, off);
      if (op == kOpConnection) {
        add_connection(r, chunk_off);
      } else if (op == kOpMessageData) {
        const std::uint32_t id = ros1_field<std::uint32_t>(r.h, "conn", where, off);
        if (!conns_.count(id))
          bag_detail::fail_at(where, off, "message on connection " + std::to_string(id) + " before its connection record");
        if (!deliver(r, off, chunk_off, true, chunk_off, visit, index)) return false;
      } else {
        bag_detail::fail_at(where, off, "record op 0x" + hex(op) + " inside a chunk");
      }
    }
    return true;
  }

  bag_detail::FileBytes bytes_;
  std::map<std::uint32_t, BagConnection> conns_;
  std::map<std::string, int> chunks_by_compression_;
};

}  // namespace

std::unique_ptr<BagReader> open_ros1_bag_bytes(std::vector<std::uint8_t> bytes, std::string name) {
  return std::make_unique<Ros1BagReader>(bag_detail::own_bytes(std::move(bytes)), std::move(name));
}

namespace bag_detail {
std::unique_ptr<BagReader> open_ros1_file(const std::string& path) {
  return std::make_unique<Ros1BagReader>(map_file(path), path);
}
}  // namespace bag_detail

}  // namespace rescuemap
