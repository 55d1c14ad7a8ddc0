#pragma once
// What a nearest-neighbour query returns.

#include <cstdint>
#include <limits>

namespace rescuemap {

struct Neighbor {
  static constexpr std::uint32_t kNone = std::numeric_limits<std::uint32_t>::max();
  std::uint32_t index = kNone;  // index into the point set the index was built over
  float sq_dist = std::numeric_limits<float>::infinity();  // squared Euclidean distance, m^2
  bool found() const { return index != kNone; }
};

}  // namespace rescuemap
