#include "rescuemap/io/dump.hpp"

#include <array>
#include <bit>
#include <cerrno>
#include <cstring>
#include <fstream>
#include <iterator>

#include "rescuemap/core/error.hpp"
#include "rescuemap/io/input_file.hpp"
#include "rescuemap/io/io_error.hpp"

static_assert(std::endian::native == std::endian::little, "the dump format is little-endian; add byte swapping");

namespace rescuemap {

namespace {
constexpr char kMagic[8] = {'R', 'M', 'D', 'U', 'M', 'P', '\0', '\1'};
constexpr std::uint32_t kVersion = 1;
constexpr std::uint32_t kRecordMagic = 0x43455252u;  // "RREC"
constexpr std::uint32_t kConfig = 1, kScan = 2, kPoses = 3, kEnd = 4;
constexpr std::size_t kRecordHeader = 16;  // magic, type, u64 length
constexpr const char* kFinalName = "dump.rmd";
constexpr const char* kPartName = "dump.rmd.part";

std::array<std::uint32_t, 256> make_crc_table() {
  std::array<std::uint32_t, 256> t{};
  for (std::uint32_t n = 0; n < 256; ++n) {
    std::uint32_t c = n;
    for (int k = 0; k < 8; ++k) c = (c & 1u) ? 0xEDB88320u ^ (c >> 1) : c >> 1;
    t[n] = c;
  }
  return t;
}

template <typename T>
void put(std::vector<unsigned char>& out, const T& v) {
  const auto* p = reinterpret_cast<const unsigned char*>(&v);
  out.insert(out.end(), p, p + sizeof(T));
}

void put_matrix(std::vector<unsigned char>& out, const Transform& T, int rows) {
  for (int r = 0; r < rows; ++r)
    for (int c = 0; c < 4; ++c) put(out, T.matrix()(r, c));
}

// Bounds-checked reading of one record's payload; offsets in errors are file offsets.
class Cursor {
 public:
  Cursor(const std::string& file, const unsigned char* data, std::size_t size, std::uint64_t base)
      : file_(file), data_(data), size_(size), base_(base) {}
  template <typename T>
  T get() {
    need(sizeof(T));
    T v;
    std::memcpy(&v, data_ + pos_, sizeof(T));
    pos_ += sizeof(T);
    return v;
  }
  const unsigned char* take(std::size_t n) {
    need(n);
    const unsigned char* p = data_ + pos_;
    pos_ += n;
    return p;
  }
  std::size_t remaining() const { return size_ - pos_; }
  [[noreturn]] void fail(const std::string& what) const {
    throw ParseError(file_, ParseError::Where::kByte, base_ + pos_, what);
  }

 private:
  void need(std::size_t n) const {
    if (n > size_ - pos_) fail("record payload too short");
  }
  const std::string& file_;
  const unsigned char* data_;
  std::size_t size_;
  std::uint64_t base_;
  std::size_t pos_ = 0;
};

Transform get_matrix(Cursor& c, int rows) {
  Eigen::Matrix4d M = Eigen::Matrix4d::Identity();
  for (int r = 0; r < rows; ++r)
    for (int col = 0; col < 4; ++col) M(r, col) = c.get<double>();
  if (!M.allFinite()) c.fail("pose is not finite");
  Transform T;
  T.matrix() = M;
  return T;
}
}  // namespace

std::uint32_t crc32(const void* data, std::size_t size, std::uint32_t crc) {
  static const std::array<std::uint32_t, 256> table = make_crc_table();  // constant data, not a setting
  const auto* p = static_cast<const unsigned char*>(data);
  crc = ~crc;
  for (std::size_t i = 0; i < size; ++i) crc = table[(crc ^ p[i]) & 0xFFu] ^ (crc >> 8);
  return ~crc;
}

DumpWriter::DumpWriter(const std::filesystem::path& dir, const std::string& config_yaml) : dir_(dir) {
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec) throw IoError("cannot create dump directory " + dir.string() + ": " + ec.message());
  path_ = dir / kPartName;
  std::filesystem::remove(dir / kFinalName, ec);  // a new run replaces an old dump
  file_ = std::fopen(path_.c_str(), "wb");
  if (!file_) throw IoError("cannot create " + path_.string() + ": " + std::strerror(errno));
  std::vector<unsigned char> header(kMagic, kMagic + 8);
  put(header, kVersion);
  put(header, std::uint32_t{0});
  if (std::fwrite(header.data(), 1, header.size(), file_) != header.size() || std::fflush(file_) != 0)
    throw IoError("cannot write " + path_.string() + ": " + std::strerror(errno));
  if (!config_yaml.empty()) write_record(kConfig, std::vector<unsigned char>(config_yaml.begin(), config_yaml.end()));
}

DumpWriter::~DumpWriter() {
  try {
    close();
  } catch (...) {
    // A destructor must not throw; the .part file stays readable.
  }
}

void DumpWriter::write_record(std::uint32_t type, const std::vector<unsigned char>& payload) {
  if (!file_) throw std::logic_error("DumpWriter: write after close()");
  std::vector<unsigned char> rec;
  rec.reserve(payload.size() + kRecordHeader + 4);
  put(rec, kRecordMagic);
  put(rec, type);
  put(rec, static_cast<std::uint64_t>(payload.size()));
  rec.insert(rec.end(), payload.begin(), payload.end());
  const std::uint32_t crc = crc32(rec.data() + 4, rec.size() - 4);
  put(rec, crc);
  // One write + flush per record: a killed run loses at most the record in flight.
  // errno says why (ENOSPC "No space left on device", EIO, EDQUOT): the operator needs that.
  if (std::fwrite(rec.data(), 1, rec.size(), file_) != rec.size() || std::fflush(file_) != 0)
    throw IoError("cannot write " + path_.string() + ": " + std::strerror(errno));
}

void DumpWriter::write_scan(const DumpScan& scan) {
  scan.cloud.check_consistent();
  std::vector<unsigned char> p;
  p.reserve(4 + 8 + 128 + 9 + scan.cloud.size() * 16);
  put(p, static_cast<std::int32_t>(scan.index));
  put(p, scan.stamp);
  put_matrix(p, scan.T_odom_scan, 4);
  put(p, static_cast<std::uint64_t>(scan.cloud.size()));
  put(p, static_cast<std::uint8_t>(scan.cloud.has_intensity() ? 1 : 0));
  for (const Point3f& q : scan.cloud.points) {
    put(p, q.x());
    put(p, q.y());
    put(p, q.z());
  }
  for (float v : scan.cloud.intensity) put(p, v);
  write_record(kScan, p);
}

void DumpWriter::write_poses(const DumpPoses& poses) {
  std::vector<unsigned char> p;
  put(p, poses.pose_version);
  put(p, static_cast<std::uint32_t>(poses.poses.size()));
  for (const auto& [index, T] : poses.poses) {
    put(p, static_cast<std::int32_t>(index));
    put_matrix(p, T, 3);
  }
  write_record(kPoses, p);
}

void DumpWriter::close() {
  if (!file_) return;
  write_record(kEnd, {});
  std::FILE* f = file_;
  file_ = nullptr;
  if (std::fclose(f) != 0) throw IoError("cannot close " + path_.string() + ": " + std::strerror(errno));
  std::error_code ec;
  std::filesystem::rename(path_, dir_ / kFinalName, ec);
  if (ec) throw IoError("cannot rename " + path_.string() + ": " + ec.message());
  path_ = dir_ / kFinalName;
}

bool is_dump(const std::filesystem::path& p) {
  std::error_code ec;
  if (std::filesystem::is_directory(p, ec))
    return std::filesystem::exists(p / kFinalName, ec) || std::filesystem::exists(p / kPartName, ec);
  const std::string name = p.filename().string();
  return (name.ends_with(".rmd") || name.ends_with(".rmd.part")) && std::filesystem::exists(p, ec);
}

std::filesystem::path dump_file(const std::filesystem::path& p) {
  std::error_code ec;
  if (!std::filesystem::is_directory(p, ec)) {
    if (!std::filesystem::exists(p, ec)) throw ParseError(p.string(), ParseError::Where::kNone, 0, "no such dump");
    return p;
  }
  if (std::filesystem::exists(p / kFinalName, ec)) return p / kFinalName;
  if (std::filesystem::exists(p / kPartName, ec)) return p / kPartName;
  throw ParseError(p.string(), ParseError::Where::kNone, 0, "directory holds no dump.rmd or dump.rmd.part");
}

DumpContents read_dump(const std::filesystem::path& dir_or_file) {
  DumpContents out;
  out.file = dump_file(dir_or_file);
  const std::string name = out.file.string();
  require_regular_file(out.file);  // a FIFO named dump.rmd would block, a device never end
  std::ifstream in(out.file, std::ios::binary);
  if (!in) throw ParseError(name, ParseError::Where::kNone, 0, "cannot open");
  const std::vector<unsigned char> data((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  if (data.size() < 16 || std::memcmp(data.data(), kMagic, 8) != 0)
    throw ParseError(name, ParseError::Where::kByte, 0, "not a rescuemap dump (bad magic)");
  std::uint32_t version;
  std::memcpy(&version, data.data() + 8, 4);
  if (version != kVersion)
    throw ParseError(name, ParseError::Where::kByte, 8, "unsupported dump version " + std::to_string(version));
  std::uint64_t pos = 16;
  out.valid_bytes = pos;
  while (pos < data.size()) {
    const std::uint64_t left = data.size() - pos;
    if (left < kRecordHeader + 4) {
      out.truncated = true;
      break;
    }
    std::uint32_t magic, type;
    std::uint64_t len;
    std::memcpy(&magic, data.data() + pos, 4);
    std::memcpy(&type, data.data() + pos + 4, 4);
    std::memcpy(&len, data.data() + pos + 8, 8);
    if (magic != kRecordMagic) throw ParseError(name, ParseError::Where::kByte, pos, "bad record magic");
    if (len > left - kRecordHeader - 4) {
      out.truncated = true;  // the file ends inside this record: a killed run
      break;
    }
    std::uint32_t crc;
    std::memcpy(&crc, data.data() + pos + kRecordHeader + len, 4);
    if (crc != crc32(data.data() + pos + 4, kRecordHeader - 4 + len))
      throw ParseError(name, ParseError::Where::kByte, pos, "record checksum mismatch (corrupt dump)");
    Cursor c(name, data.data() + pos + kRecordHeader, len, pos + kRecordHeader);
    switch (type) {
      case kConfig: {
        const unsigned char* s = c.take(len);
        out.config_yaml.assign(reinterpret_cast<const char*>(s), len);
        break;
      }
      case kScan: {
        DumpScan s;
        s.index = c.get<std::int32_t>();
        s.stamp = c.get<double>();
        s.T_odom_scan = get_matrix(c, 4);
        const auto n = c.get<std::uint64_t>();
        const auto has_intensity = c.get<std::uint8_t>();
        if (has_intensity > 1) c.fail("bad intensity flag");
        const std::uint64_t per_point = has_intensity ? 16 : 12;
        if (n > c.remaining() / per_point || n * per_point != c.remaining())
          c.fail("point count " + std::to_string(n) + " does not match the record length");
        s.cloud.points.resize(n);
        for (auto& q : s.cloud.points) {
          const float x = c.get<float>(), y = c.get<float>(), z = c.get<float>();
          q = Point3f(x, y, z);
        }
        if (has_intensity) {
          s.cloud.intensity.resize(n);
          for (auto& v : s.cloud.intensity) v = c.get<float>();
        }
        out.scans.push_back(std::move(s));
        break;
      }
      case kPoses: {
        DumpPoses p;
        p.pose_version = c.get<std::uint64_t>();
        const auto n = c.get<std::uint32_t>();
        if (static_cast<std::uint64_t>(n) * 100 != c.remaining()) c.fail("pose count does not match the record length");
        for (std::uint32_t k = 0; k < n; ++k) {
          const int index = c.get<std::int32_t>();
          p.poses.emplace_back(index, get_matrix(c, 3));
        }
        out.pose_updates.push_back(std::move(p));
        break;
      }
      case kEnd:
        out.complete = true;
        break;
      default:
        throw ParseError(name, ParseError::Where::kByte, pos + 4, "unknown record type " + std::to_string(type));
    }
    pos += kRecordHeader + len + 4;
    out.valid_bytes = pos;
    if (out.complete) break;
  }
  return out;
}

}  // namespace rescuemap
