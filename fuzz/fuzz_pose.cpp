// libFuzzer target for the 3DTK .pose and the plain-text pose parsers.

#include <cstddef>
#include <cstdint>
#include <string_view>

#include "rescuemap/core/error.hpp"
#include "rescuemap/io/pose_io.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  try {
    (void)rescuemap::parse_pose_3dtk(text, "fuzz.pose");
  } catch (const rescuemap::ParseError&) {
  }
  try {
    (void)rescuemap::parse_pose_text(text, "fuzz.txt");
  } catch (const rescuemap::ParseError&) {
  }
  return 0;
}
