#include "rescuemap/io/atomic_file.hpp"

#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <random>
#include <string>
#include <system_error>

#include "rescuemap/io/io_error.hpp"

namespace rescuemap {

void write_file_atomic(const std::filesystem::path& path, std::string_view data) {
  // A random suffix keeps concurrent writers of the same target from sharing a temp file.
  std::random_device rd;
  const std::filesystem::path tmp =
      path.string() + ".tmp" + std::to_string(::getpid()) + "-" + std::to_string(rd());
  std::FILE* f = std::fopen(tmp.c_str(), "wb");
  if (f == nullptr)
    throw IoError(path.string() + ": cannot create temporary file " + tmp.string() + ": " +
                  std::strerror(errno));
  bool ok = std::fwrite(data.data(), 1, data.size(), f) == data.size();
  ok = (std::fflush(f) == 0) && ok;
  ok = (::fsync(::fileno(f)) == 0) && ok;
  ok = (std::fclose(f) == 0) && ok;
  std::error_code ec;
  if (!ok) {
    const std::string why = std::strerror(errno);
    std::filesystem::remove(tmp, ec);
    throw IoError(path.string() + ": write failed: " + why);
  }
  std::filesystem::rename(tmp, path, ec);
  if (ec) {
    std::error_code ignored;
    std::filesystem::remove(tmp, ignored);
    throw IoError(path.string() + ": cannot replace file: " + ec.message());
  }
}

}  // namespace rescuemap
