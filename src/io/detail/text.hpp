#pragma once
// Internal helpers shared by the text parsers and all writers: whole-file reads,
// atomic writes, a line cursor that knows its line number, and exact number
// parsing/printing (std::from_chars / std::to_chars: locale-independent, and the
// shortest round-trip form, so ASCII files written by us read back bit-exact).

#include <charconv>
#include <cstddef>
#include <filesystem>
#include <string>
#include <string_view>

#include "rescuemap/core/error.hpp"
#include "rescuemap/io/atomic_file.hpp"

namespace rescuemap::io_detail {

// Whole file into memory (rescuemap::read_input_file: non-regular files are refused).
std::string read_file_bytes(const std::filesystem::path& path);

// The public atomic writer, under its old internal name for the format writers.
using rescuemap::write_file_atomic;

// Walks a text buffer line by line; '\r' before '\n' is dropped. Line numbers are 1-based.
class LineCursor {
 public:
  LineCursor(std::string_view text, std::string name) : text_(text), name_(std::move(name)) {}
  // Moves to the next line; false at the end of the text.
  bool next();
  std::string_view line() const { return line_; }
  std::size_t line_number() const { return line_no_; }
  std::size_t rest_offset() const { return pos_; }  // byte offset just after the current line
  const std::string& name() const { return name_; }
  [[noreturn]] void fail(const std::string& what) const;

 private:
  std::string_view text_;
  std::string name_;
  std::string_view line_;
  std::size_t pos_ = 0;
  std::size_t line_no_ = 0;
};

inline bool is_space(char c) { return c == ' ' || c == '\t' || c == '\r' || c == '\f' || c == '\v'; }

// Splits off the next whitespace-separated token of `s` (also at ',' when commas is true).
// Returns false when only whitespace is left.
inline bool next_token(std::string_view& s, std::string_view& token, bool commas = false) {
  std::size_t i = 0;
  while (i < s.size() && (is_space(s[i]) || (commas && s[i] == ','))) ++i;
  if (i == s.size()) {
    s = {};
    return false;
  }
  std::size_t j = i;
  while (j < s.size() && !is_space(s[j]) && !(commas && s[j] == ',')) ++j;
  token = s.substr(i, j - i);
  s.remove_prefix(j);
  return true;
}

// Exact, whole-token number parsing; accepts a leading '+', "nan", "inf".
template <typename T>
bool parse_number(std::string_view token, T& value) {
  if (!token.empty() && token.front() == '+') token.remove_prefix(1);
  if (token.empty()) return false;
  const char* end = token.data() + token.size();
  auto [ptr, ec] = std::from_chars(token.data(), end, value);
  return ec == std::errc() && ptr == end;
}

// Appends the shortest text that reads back to exactly `value`.
template <typename T>
void append_number(std::string& out, T value) {
  char buf[40];
  auto [ptr, ec] = std::to_chars(buf, buf + sizeof(buf), value);
  (void)ec;  // 40 chars always suffice for float/double/int
  out.append(buf, ptr);
}

// Lower-case copy (ASCII), for case-insensitive keywords.
std::string lower(std::string_view s);

// "'abc'" for error messages, shortened to 40 characters.
std::string quote(std::string_view token);

}  // namespace rescuemap::io_detail
