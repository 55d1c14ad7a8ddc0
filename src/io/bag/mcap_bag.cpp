// MCAP (mcap.dev/spec): magic 0x89 "MCAP0\r\n", then records  opcode:u8
// length:u64 content,  strings as  len:u32 bytes,  all little-endian. Messages
// live in the data section, loose or inside Chunk records (compression "", "lz4"
// frame or "zstd", CRC-32 of the uncompressed records unless 0). We read the data
// section front to back up to DataEnd; the summary section only repeats schemas
// and channels.

#include <map>

#include "bag_bytes.hpp"
#include "rescuemap/io/bag/bag_reader.hpp"

namespace rescuemap {

namespace {

using bag_detail::Bytes;
using bag_detail::Cursor;

constexpr std::uint8_t kMcapMagic[8] = {0x89, 'M', 'C', 'A', 'P', '0', '\r', '\n'};

enum McapOp : std::uint8_t {
  kMcapHeader = 0x01,
  kMcapFooter = 0x02,
  kMcapSchema = 0x03,
  kMcapChannel = 0x04,
  kMcapMessage = 0x05,
  kMcapChunk = 0x06,
  kMcapDataEnd = 0x0F,
};

std::string_view mcap_string(Cursor& c, const char* what) {
  const std::uint32_t n = c.get<std::uint32_t>(what);
  return c.take_string(n, what);
}

class McapReader final : public BagReader {
 public:
  McapReader(bag_detail::FileBytes bytes, std::string name) : BagReader(std::move(name)), bytes_(std::move(bytes)) {
    const Bytes b = bytes_.bytes;
    if (b.size() < 8 || std::memcmp(b.data(), kMcapMagic, 8) != 0)
      bag_detail::fail_at(file_, 0, "not an MCAP file (no 0x89 'MCAP0' magic)");
  }
  BagFormat format() const override { return BagFormat::kMcap; }

  std::vector<const BagConnection*> connections() const override {
    std::vector<const BagConnection*> v;
    for (const auto& [id, c] : channels_) v.push_back(&c);
    return v;
  }

  void read(const Visitor& visit) override {
    chunks_by_compression_.clear();
    Cursor c(bytes_.bytes.subspan(8), file_, 8, "MCAP record");
    std::size_t index = 0;
    bool first = true;
    while (true) {
      if (c.done()) bag_detail::fail_at(file_, c.offset(), "MCAP file ends without a DataEnd or Footer record (truncated?)");
      const std::uint64_t off = c.offset();
      const std::uint8_t op = c.get<std::uint8_t>("record opcode");
      const std::uint64_t len = c.get<std::uint64_t>("record length");
      Cursor body(c.take(len, "record body"), file_, off + 9, "MCAP record");
      if (first && op != kMcapHeader) bag_detail::fail_at(file_, off, "first record is not the MCAP Header");
      first = false;
      if (op == kMcapDataEnd || op == kMcapFooter) break;
      if (op == kMcapChunk) {
        body.get<std::uint64_t>("chunk start time");
        body.get<std::uint64_t>("chunk end time");
        const std::uint64_t usize = body.get<std::uint64_t>("chunk uncompressed size");
        const std::uint32_t crc = body.get<std::uint32_t>("chunk CRC");
        const std::string_view comp = mcap_string(body, "chunk compression");
        const std::uint64_t rlen = body.get<std::uint64_t>("chunk records length");
        const Bytes recs = body.take(rlen, "chunk records");
        ++chunks_by_compression_[comp.empty() ? std::string("none") : std::string(comp)];
        std::vector<std::uint8_t> owned;
        Bytes inner = recs;
        if (comp.empty()) {
          if (usize != recs.size())
            bag_detail::fail_at(file_, off, "uncompressed chunk of " + std::to_string(recs.size()) +
                                                " bytes claims " + std::to_string(usize));
        } else if (comp == "zstd" || comp == "lz4") {
          owned = bag_detail::decompress(comp, recs, usize, file_, off);
          inner = Bytes(owned.data(), owned.size());
        } else {
          bag_detail::fail_at(file_, off, "unknown chunk compression '" + std::string(comp) + "' (MCAP: '', lz4, zstd)");
        }
        if (crc != 0 && bag_detail::crc32_of(inner) != crc)
          bag_detail::fail_at(file_, off, "chunk CRC-32 mismatch (stored " + std::to_string(crc) + ", computed " +
                                              std::to_string(bag_detail::crc32_of(inner)) + ")");
        const std::string where = file_ + " (chunk at byte " + std::to_string(off) + ")";
        Cursor cc(inner, where, 0, "MCAP chunk record");
        while (!cc.done()) {
          const std::uint64_t ioff = cc.offset();
          const std::uint8_t iop = cc.get<std::uint8_t>("record opcode");
          const std::uint64_t ilen = cc.get<std::uint64_t>("record length");
          Cursor ib(cc.take(ilen, "record body"), where, ioff + 9, "MCAP chunk record");
          if (!handle(iop, ib, ioff, true, off, visit, index, where)) return;
        }
        continue;
      }
      if (!handle(op, body, off, false, 0, visit, index, file_)) return;
    }
  }

 protected:
  std::string format_detail() const override {
    std::string s = "MCAP, profile '" + profile_ + "', chunks:";
    for (const auto& [k, n] : chunks_by_compression_) s += " " + k + " " + std::to_string(n);
    return s;
  }

 private:
  struct Schema {
    std::string name, encoding, data;
  };

  bool handle(std::uint8_t op, Cursor& b, std::uint64_t off, bool in_chunk, std::uint64_t chunk_off, const Visitor& visit,
              std::size_t& index, const std::string& where) {
    switch (op) {
      case kMcapHeader:
        profile_ = std::string(mcap_string(b, "header profile"));
        return true;
      case kMcapSchema: {
        const std::uint16_t id = b.get<std::uint16_t>("schema id");
        Schema s;
        s.name = std::string(mcap_string(b, "schema name"));
        s.encoding = std::string(mcap_string(b, "schema encoding"));
        s.data = std::string(mcap_string(b, "schema data"));
        if (id == 0) bag_detail::fail_at(where, off, "schema id 0 is reserved");
        schemas_.emplace(id, std::move(s));
        return true;
      }
      case kMcapChannel: {
        const std::uint16_t id = b.get<std::uint16_t>("channel id");
        const std::uint16_t schema_id = b.get<std::uint16_t>("channel schema id");
        BagConnection c;
        c.id = id;
        c.topic = std::string(mcap_string(b, "channel topic"));
        c.encoding_name = std::string(mcap_string(b, "channel message encoding"));
        c.encoding = c.encoding_name == "cdr" ? MessageEncoding::kCdr
                     : c.encoding_name == "ros1" ? MessageEncoding::kRos1 : MessageEncoding::kOther;
        if (schema_id != 0) {
          auto it = schemas_.find(schema_id);
          if (it == schemas_.end())
            bag_detail::fail_at(where, off, "channel " + std::to_string(id) + " (" + c.topic + ") names schema " +
                                                std::to_string(schema_id) + ", which was not defined before");
          c.type = bag_detail::normalise_type(it->second.name);
          c.definition = it->second.data;
        }
        channels_.try_emplace(id, std::move(c));
        return true;
      }
      case kMcapMessage: {
        const std::uint16_t ch = b.get<std::uint16_t>("message channel id");
        b.get<std::uint32_t>("message sequence");
        const std::uint64_t log_time = b.get<std::uint64_t>("message log time");
        b.get<std::uint64_t>("message publish time");
        auto it = channels_.find(ch);
        if (it == channels_.end())
          bag_detail::fail_at(where, off, "message on channel " + std::to_string(ch) + " before its Channel record");
        if (log_time > static_cast<std::uint64_t>(INT64_MAX)) bag_detail::fail_at(where, off, "message log time out of range");
        BagMessageView m;
        m.connection = &it->second;
        m.stamp_ns = static_cast<std::int64_t>(log_time);
        m.index = index++;
        m.offset = off;
        m.in_chunk = in_chunk;
        m.chunk_offset = chunk_off;
        m.data = b.take(b.left(), "message data");
        return visit(m);
      }
      default:
        return true;  // attachments, metadata, message indexes, statistics: not needed here
    }
  }

  bag_detail::FileBytes bytes_;
  std::string profile_;
  std::map<std::uint16_t, Schema> schemas_;
  std::map<std::uint16_t, BagConnection> channels_;
  std::map<std::string, int> chunks_by_compression_;
};

}  // namespace

std::unique_ptr<BagReader> open_mcap_bytes(std::vector<std::uint8_t> bytes, std::string name) {
  return std::make_unique<McapReader>(bag_detail::own_bytes(std::move(bytes)), std::move(name));
}

namespace bag_detail {
std::unique_ptr<BagReader> open_mcap_file(const std::string& path) {
  return std::make_unique<McapReader>(map_file(path), path);
}
}  // namespace bag_detail

}  // namespace rescuemap
