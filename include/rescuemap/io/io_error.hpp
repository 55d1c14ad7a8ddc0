#pragma once
// The file system failed (cannot create, write or rename a file). Not a parse
// error: the input was fine, the machine was not.

#include <stdexcept>

namespace rescuemap {

class IoError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

}  // namespace rescuemap
