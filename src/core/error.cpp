#include "rescuemap/core/error.hpp"

#include <cmath>
#include <sstream>

namespace rescuemap {

namespace {
std::string format_parse_error(const std::string& file, ParseError::Where where, std::size_t pos,
                               const std::string& what) {
  std::ostringstream s;
  s << file;
  if (where == ParseError::Where::kLine) s << ":" << pos;
  if (where == ParseError::Where::kByte) s << ": byte " << pos;
  s << ": " << what;
  return s.str();
}
}  // namespace

ParseError::ParseError(std::string file, Where where, std::size_t position, const std::string& what)
    : std::runtime_error(format_parse_error(file, where, position, what)),
      file_(std::move(file)),
      where_(where),
      position_(position) {}

void require_in_range(const char* name, double value, double lo, double hi) {
  if (std::isnan(value) || value < lo || value > hi) {
    std::ostringstream s;
    s << name << " = " << value << " is out of range [" << lo << ", " << hi << "]";
    throw InvalidArgument(s.str());
  }
}

}  // namespace rescuemap
