// File mapping, decompression (libbz2, liblz4 frames, libzstd) and CRC-32 (zlib)
// for the bag readers.

#include "bag_bytes.hpp"

#include <fcntl.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <unistd.h>

#include <bzlib.h>
#include <lz4frame.h>
#include <zlib.h>
#include <zstd.h>

#include <cerrno>
#include <limits>

namespace rescuemap::bag_detail {

namespace {
struct Mapping {
  void* p = nullptr;
  std::size_t n = 0;
  ~Mapping() {
    if (p) ::munmap(p, n);
  }
};
}  // namespace

FileBytes map_file(const std::string& path) {
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) throw ParseError(path, ParseError::Where::kNone, 0, std::string("cannot open: ") + std::strerror(errno));
  struct stat st {};
  if (::fstat(fd, &st) != 0 || !S_ISREG(st.st_mode)) {
    ::close(fd);
    throw ParseError(path, ParseError::Where::kNone, 0, "not a regular file");
  }
  FileBytes fb;
  if (st.st_size == 0) {
    ::close(fd);
    fb.owner = std::make_shared<int>(0);
    return fb;
  }
  auto m = std::make_shared<Mapping>();
  m->n = static_cast<std::size_t>(st.st_size);
  m->p = ::mmap(nullptr, m->n, PROT_READ, MAP_PRIVATE, fd, 0);
  ::close(fd);
  if (m->p == MAP_FAILED) {
    m->p = nullptr;
    throw ParseError(path, ParseError::Where::kNone, 0, std::string("cannot map: ") + std::strerror(errno));
  }
  ::madvise(m->p, m->n, MADV_SEQUENTIAL);
  fb.bytes = Bytes(static_cast<const std::uint8_t*>(m->p), m->n);
  fb.owner = m;
  return fb;
}

FileBytes own_bytes(std::vector<std::uint8_t> v) {
  auto p = std::make_shared<std::vector<std::uint8_t>>(std::move(v));
  FileBytes fb;
  fb.bytes = Bytes(p->data(), p->size());
  fb.owner = p;
  return fb;
}

std::vector<std::uint8_t> decompress(std::string_view method, Bytes in, std::uint64_t expected_size,
                                     const std::string& file, std::uint64_t offset) {
  const std::string m(method);
  if (expected_size > kMaxChunkBytes)
    fail_at(file, offset, m + " chunk claims " + std::to_string(expected_size) + " bytes uncompressed (limit " +
                              std::to_string(kMaxChunkBytes) + ")");
  if (expected_size > (static_cast<std::uint64_t>(in.size()) + 64) * kMaxCompressionRatio)
    fail_at(file, offset, m + " chunk claims " + std::to_string(expected_size) + " bytes from " +
                              std::to_string(in.size()) + " compressed: not a plausible ratio");
  std::vector<std::uint8_t> out(static_cast<std::size_t>(expected_size));
  if (m == "bz2") {
    unsigned int n = static_cast<unsigned int>(out.size());
    if (in.size() > std::numeric_limits<unsigned int>::max()) fail_at(file, offset, "bz2 chunk too large");
    const int rc = BZ2_bzBuffToBuffDecompress(reinterpret_cast<char*>(out.data()), &n,
                                              const_cast<char*>(reinterpret_cast<const char*>(in.data())),
                                              static_cast<unsigned int>(in.size()), 0, 0);
    if (rc != BZ_OK) fail_at(file, offset, "bz2 chunk does not decompress (libbz2 error " + std::to_string(rc) + ")");
    if (n != out.size())
      fail_at(file, offset, "bz2 chunk decompresses to " + std::to_string(n) + " bytes, header says " +
                                std::to_string(out.size()));
    return out;
  }
  if (m == "lz4") {
    // ROS 1 (roslz4) and MCAP both store LZ4 frames (lz4 frame format spec).
    LZ4F_dctx* ctx = nullptr;
    if (LZ4F_isError(LZ4F_createDecompressionContext(&ctx, LZ4F_VERSION))) throw std::bad_alloc();
    std::size_t in_pos = 0, out_pos = 0;
    std::size_t rc = 1;
    while (rc != 0 && in_pos < in.size()) {
      std::size_t src_n = in.size() - in_pos, dst_n = out.size() - out_pos;
      rc = LZ4F_decompress(ctx, out.data() + out_pos, &dst_n, in.data() + in_pos, &src_n, nullptr);
      if (LZ4F_isError(rc)) {
        const std::string err = LZ4F_getErrorName(rc);
        LZ4F_freeDecompressionContext(ctx);
        fail_at(file, offset, "lz4 chunk does not decompress: " + err);
      }
      in_pos += src_n;
      out_pos += dst_n;
      if (src_n == 0 && dst_n == 0) break;  // no progress: output full or input exhausted
    }
    LZ4F_freeDecompressionContext(ctx);
    if (rc != 0 || out_pos != out.size())
      fail_at(file, offset, "lz4 chunk decompresses to " + std::to_string(out_pos) + " bytes (frame " +
                                (rc == 0 ? "complete" : "incomplete") + "), header says " + std::to_string(out.size()));
    return out;
  }
  if (m == "zstd") {
    const std::size_t n = ZSTD_decompress(out.data(), out.size(), in.data(), in.size());
    if (ZSTD_isError(n)) fail_at(file, offset, std::string("zstd chunk does not decompress: ") + ZSTD_getErrorName(n));
    if (n != out.size())
      fail_at(file, offset, "zstd chunk decompresses to " + std::to_string(n) + " bytes, header says " +
                                std::to_string(out.size()));
    return out;
  }
  fail_at(file, offset, "unknown chunk compression '" + m + "' (supported: none, bz2, lz4, zstd)");
}

std::uint32_t crc32_of(Bytes b) {
  uLong c = ::crc32(0L, Z_NULL, 0);
  std::size_t pos = 0;
  while (pos < b.size()) {
    const std::size_t n = std::min<std::size_t>(b.size() - pos, 1u << 30);
    c = ::crc32(c, b.data() + pos, static_cast<uInt>(n));
    pos += n;
  }
  return static_cast<std::uint32_t>(c);
}

std::string normalise_type(std::string_view type) {
  std::string t(type);
  const auto p = t.find("/msg/");
  if (p != std::string::npos) t.erase(p, 4);
  return t;
}

}  // namespace rescuemap::bag_detail
