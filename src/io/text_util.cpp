#include "detail/text.hpp"

#include <unistd.h>

#include <cstdio>
#include <cstring>
#include <fstream>
#include <random>
#include <sstream>
#include <system_error>

#include "rescuemap/io/io_error.hpp"

namespace rescuemap::io_detail {

std::string read_file_bytes(const std::filesystem::path& path) {
  std::error_code ec;
  if (std::filesystem::is_directory(path, ec))
    throw ParseError(path.string(), ParseError::Where::kNone, 0, "is a directory, expected a file");
  std::ifstream in(path, std::ios::binary);
  if (!in) throw ParseError(path.string(), ParseError::Where::kNone, 0, "cannot open file for reading");
  std::ostringstream s;
  s << in.rdbuf();
  if (in.bad()) throw ParseError(path.string(), ParseError::Where::kNone, 0, "read error");
  return std::move(s).str();
}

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
