#pragma once
// Argument checks shared by the backends (internal header).

#include <cmath>
#include <limits>
#include <span>
#include <stdexcept>
#include <string>

#include "rescuemap/core/error.hpp"
#include "rescuemap/core/point_cloud.hpp"
#include "rescuemap/search/neighbor.hpp"

namespace rescuemap::detail {

inline void check_build_input(const char* backend, std::span<const Point3f> points) {
  if (points.empty())
    throw InvalidArgument(std::string(backend) + ": cannot build a search index over an empty point set");
  if (points.size() >= Neighbor::kNone)
    throw InvalidArgument(std::string(backend) + ": too many points for 32-bit indices");
  for (std::size_t i = 0; i < points.size(); ++i)
    if (!points[i].allFinite())
      throw InvalidArgument(std::string(backend) + ": point " + std::to_string(i) + " has a non-finite coordinate");
}

inline void check_query(const char* backend, bool built, const Point3f& q) {
  if (!built) throw std::logic_error(std::string(backend) + ": query before build()");
  if (!q.allFinite()) throw InvalidArgument(std::string(backend) + ": query point has a non-finite coordinate");
}

inline void check_distance(const char* backend, const char* what, float d) {
  if (!(d >= 0.0F))
    throw InvalidArgument(std::string(backend) + ": " + what + " = " + std::to_string(d) +
                          " is out of range [0, inf] (metres)");
}

// The interface's bound is inclusive (a neighbour at exactly max_dist counts), while
// the peers' result sets test dist < worst: their bound is the next value up.
template <typename T>
T inclusive_bound(float limit) {
  return std::nextafter(static_cast<T>(limit), std::numeric_limits<T>::infinity());
}

inline void check_hints(const char* backend, std::size_t hints, std::size_t queries) {
  if (hints != queries)
    throw InvalidArgument(std::string(backend) + ": " + std::to_string(hints) + " hints for " +
                          std::to_string(queries) + " queries");
}

inline void check_batch(std::size_t queries, std::size_t out, int threads) {
  if (out != queries)
    throw InvalidArgument("nearest_batch: output size " + std::to_string(out) + " != " + std::to_string(queries) +
                          " queries");
  require_in_range("threads", threads, 1, 1024);
}

}  // namespace rescuemap::detail
