#include "detail/text.hpp"

#include <unistd.h>

#include <cstdio>
#include <cstring>
#include <fstream>
#include <random>
#include <sstream>
#include <system_error>

#include "rescuemap/io/input_file.hpp"
#include "rescuemap/io/io_error.hpp"

namespace rescuemap {

namespace {

const char* kind_of(std::filesystem::file_type t) {
  switch (t) {
    case std::filesystem::file_type::directory: return "a directory";
    case std::filesystem::file_type::fifo: return "a FIFO (named pipe)";
    case std::filesystem::file_type::character: return "a character device";
    case std::filesystem::file_type::block: return "a block device";
    case std::filesystem::file_type::socket: return "a socket";
    case std::filesystem::file_type::not_found: return "missing";
    default: return "not a regular file";
  }
}

}  // namespace

void require_regular_file(const std::filesystem::path& path) {
  // status() follows symlinks, so "x.xyz -> /dev/zero" is judged by what it points to. Opening a
  // FIFO would block until a writer appears and a device never ends: refuse both before open().
  std::error_code ec;
  const auto st = std::filesystem::status(path, ec);
  if (ec && st.type() != std::filesystem::file_type::not_found)
    throw ParseError(path.string(), ParseError::Where::kNone, 0, "cannot stat: " + ec.message());
  if (st.type() == std::filesystem::file_type::not_found)
    throw ParseError(path.string(), ParseError::Where::kNone, 0, "cannot open file for reading: no such file");
  if (st.type() != std::filesystem::file_type::regular)
    throw ParseError(path.string(), ParseError::Where::kNone, 0,
                     std::string("is ") + kind_of(st.type()) + ", expected a regular file");
}

std::string read_input_file(const std::filesystem::path& path) {
  require_regular_file(path);
  std::ifstream in(path, std::ios::binary);
  if (!in) throw ParseError(path.string(), ParseError::Where::kNone, 0, "cannot open file for reading");
  std::ostringstream s;
  s << in.rdbuf();
  if (in.bad()) throw ParseError(path.string(), ParseError::Where::kNone, 0, "read error");
  return std::move(s).str();
}

}  // namespace rescuemap

namespace rescuemap::io_detail {

std::string read_file_bytes(const std::filesystem::path& path) { return read_input_file(path); }

bool LineCursor::next() {
  if (pos_ >= text_.size()) return false;
  const std::size_t nl = text_.find('\n', pos_);
  const std::size_t end = nl == std::string_view::npos ? text_.size() : nl;
  line_ = text_.substr(pos_, end - pos_);
  if (!line_.empty() && line_.back() == '\r') line_.remove_suffix(1);
  pos_ = nl == std::string_view::npos ? text_.size() : nl + 1;
  ++line_no_;
  return true;
}

void LineCursor::fail(const std::string& what) const {
  throw ParseError(name_, ParseError::Where::kLine, line_no_ == 0 ? 1 : line_no_, what);
}

std::string lower(std::string_view s) {
  std::string out(s);
  for (char& c : out)
    if (c >= 'A' && c <= 'Z') c = static_cast<char>(c - 'A' + 'a');
  return out;
}

std::string quote(std::string_view token) {
  std::string t(token.substr(0, 40));
  for (char& c : t)
    if (static_cast<unsigned char>(c) < 32 || static_cast<unsigned char>(c) > 126) c = '?';
  return "'" + t + (token.size() > 40 ? "...'" : "'");
}

}  // namespace rescuemap::io_detail
