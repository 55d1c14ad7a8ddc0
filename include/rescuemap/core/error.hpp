#pragma once
// Error types shared by all layers. The core never prints: it throws, and the
// application layer turns the exception into a message and an exit code.

#include <stdexcept>
#include <string>

namespace rescuemap {

// A parameter outside its allowed range, or an argument the function cannot use
// (empty cloud where points are needed, NaN query, ...). The message names the
// parameter and the allowed range.
class InvalidArgument : public std::invalid_argument {
 public:
  using std::invalid_argument::invalid_argument;
};

// A feature this build of the library does not contain (an optional peer
// library was not found when it was configured). An InvalidArgument, so front
// ends report it as a bad choice of option; the message names what is missing.
class Unavailable : public InvalidArgument {
 public:
  using InvalidArgument::InvalidArgument;
};

// Malformed input data. The I/O layer fills in the file and the line (text
// formats, 1-based) or byte offset (binary formats, 0-based).
class ParseError : public std::runtime_error {
 public:
  enum class Where { kNone, kLine, kByte };
  ParseError(std::string file, Where where, std::size_t position, const std::string& what);
  const std::string& file() const { return file_; }
  Where where() const { return where_; }
  std::size_t position() const { return position_; }

 private:
  std::string file_;
  Where where_;
  std::size_t position_;
};

// Throws InvalidArgument "<name> = <value> is out of range [lo, hi]" unless lo <= value <= hi.
void require_in_range(const char* name, double value, double lo, double hi);

}  // namespace rescuemap
