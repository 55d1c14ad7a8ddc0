#pragma once
// Internal to the bag readers: bounded little-endian reads over a byte span
// that throw ParseError with the file and the absolute byte offset, the file's
// bytes (memory-mapped, or owned for tests and fuzzers), and decompression
// with the output size checked before anything is allocated.

#include <cstdint>
#include <cstring>
#include <memory>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "rescuemap/core/error.hpp"

namespace rescuemap::bag_detail {

using Bytes = std::span<const std::uint8_t>;

// The whole file, read-only: an mmap of the file or a vector (owner keeps it alive).
struct FileBytes {
  Bytes bytes;
  std::shared_ptr<void> owner;
};
FileBytes map_file(const std::string& path);  // throws ParseError (cannot open) naming the file
FileBytes own_bytes(std::vector<std::uint8_t> v);

[[noreturn]] inline void fail_at(const std::string& file, std::uint64_t offset, const std::string& what) {
  throw ParseError(file, ParseError::Where::kByte, static_cast<std::size_t>(offset), what);
}

// Reads little-endian fields from `data`; `base` is the offset of data[0] in the
// file (or in a chunk), for error messages.
class Cursor {
 public:
  Cursor(Bytes data, const std::string& file, std::uint64_t base, const char* context)
      : data_(data), file_(&file), base_(base), context_(context) {}
  std::size_t pos() const { return pos_; }
  std::size_t left() const { return data_.size() - pos_; }
  bool done() const { return pos_ == data_.size(); }
  std::uint64_t offset() const { return base_ + pos_; }
  void need(std::uint64_t n, const char* what) const {
    if (n > left())
      fail_at(*file_, offset(), std::string(context_) + ": truncated " + what + " (needs " + std::to_string(n) +
                                    " bytes, " + std::to_string(left()) + " left)");
  }
  template <typename T>
  T get(const char* what) {
    need(sizeof(T), what);
    T v;
    std::memcpy(&v, data_.data() + pos_, sizeof(T));  // the formats are little-endian, as is every host we build for
    pos_ += sizeof(T);
    return v;
  }
  Bytes take(std::uint64_t n, const char* what) {
    need(n, what);
    Bytes b = data_.subspan(pos_, static_cast<std::size_t>(n));
    pos_ += static_cast<std::size_t>(n);
    return b;
  }
  std::string_view take_string(std::uint64_t n, const char* what) {
    Bytes b = take(n, what);
    return {reinterpret_cast<const char*>(b.data()), b.size()};
  }
  void skip(std::uint64_t n, const char* what) { take(n, what); }
  [[noreturn]] void fail(const std::string& what) const { fail_at(*file_, offset(), std::string(context_) + ": " + what); }
  const std::string& file() const { return *file_; }

 private:
  Bytes data_;
  const std::string* file_;
  std::uint64_t base_;
  const char* context_;
  std::size_t pos_ = 0;
};

// Decompresses `in` into exactly `expected_size` bytes ("bz2", "lz4" frame, "zstd").
// The caller checks expected_size against a sane bound first (kMaxChunkBytes).
// Throws ParseError at `offset` when the data does not decode to that size.
std::vector<std::uint8_t> decompress(std::string_view method, Bytes in, std::uint64_t expected_size,
                                     const std::string& file, std::uint64_t offset);

// A chunk claiming more than this uncompressed is refused before allocating
// (ROS 1 and MCAP writers use 768 KiB to a few MiB; 1 GiB leaves room for huge clouds).
inline constexpr std::uint64_t kMaxChunkBytes = 1ull << 30;
// Compression ratios above this are refused too (bz2/zstd of zeros reach ~1000:1 at most in practice).
inline constexpr std::uint64_t kMaxCompressionRatio = 4096;

std::uint32_t crc32_of(Bytes b);

// "sensor_msgs/msg/PointCloud2" -> "sensor_msgs/PointCloud2".
std::string normalise_type(std::string_view type);

}  // namespace rescuemap::bag_detail
