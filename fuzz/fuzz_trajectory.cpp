// libFuzzer target for the trajectory parser (TUM / KITTI / bun.conf detection).

#include <cstddef>
#include <cstdint>
#include <string_view>

#include "rescuemap/core/error.hpp"
#include "rescuemap/io/trajectory_io.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  try {
    const rescuemap::Trajectory t =
        rescuemap::parse_trajectory(std::string_view(reinterpret_cast<const char*>(data), size), "fuzz.txt");
    if (t.stamps.size() != t.poses.size() || t.poses.empty()) __builtin_trap();
  } catch (const rescuemap::ParseError&) {
  }
  return 0;
}
