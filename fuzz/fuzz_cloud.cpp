// libFuzzer target for one point cloud parser (RESCUEMAP_FUZZ_FORMAT picks it).
// Malformed input must end in ParseError, never in a crash, a sanitizer report,
// a hang or an unbounded allocation; any other exception is a bug.

#include <cstddef>
#include <cstdint>
#include <span>

#include "rescuemap/core/error.hpp"
#include "rescuemap/io/cloud_io.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::span<const char> bytes(reinterpret_cast<const char*>(data), size);
  rescuemap::ReadOptions o;
  o.drop_non_finite = true;
  o.drop_zero = true;
  o.min_range = 0.1;
  o.max_range = 100.0;
  try {
    rescuemap::ReadStats st;
    const rescuemap::PointCloud c =
        rescuemap::parse_cloud(bytes, rescuemap::CloudFormat::RESCUEMAP_FUZZ_FORMAT, "fuzz", o, &st);
    c.check_consistent();
    if (c.size() + st.dropped() != st.read) __builtin_trap();
  } catch (const rescuemap::ParseError&) {
  }
  return 0;
}
