// libFuzzer target for the 3DTK .frames parser.

#include <cstddef>
#include <cstdint>
#include <string_view>

#include "rescuemap/core/error.hpp"
#include "rescuemap/io/pose_io.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  try {
    const auto frames = rescuemap::parse_frames(std::string_view(reinterpret_cast<const char*>(data), size), "fuzz.frames");
    if (frames.empty()) __builtin_trap();  // the parser promises at least one frame or an error
  } catch (const rescuemap::ParseError&) {
  }
  return 0;
}
