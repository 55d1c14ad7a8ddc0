#pragma once
// Result collectors for k-NN and radius search in our trees (internal header).

#include <algorithm>
#include <cstdint>
#include <vector>

#include "rescuemap/search/neighbor.hpp"

namespace rescuemap::detail {

// Keeps the k best (d², id) pairs sorted; bound() is the k-th distance once full.
struct KnnCollector {
  std::size_t k;
  float limit;
  std::vector<Neighbor>& out;
  float bound() const { return out.size() == k ? out.back().sq_dist : limit; }
  std::size_t capacity() const { return k; }  // most results ever kept
  void add(float d, std::uint32_t id) {
    if (out.size() == k) {
      if (d >= out.back().sq_dist) return;  // ties with the k-th: keep the first found
      out.pop_back();
    }
    auto it = std::upper_bound(out.begin(), out.end(), d, [](float v, const Neighbor& n) { return v < n.sq_dist; });
    out.insert(it, Neighbor{id, d});
  }
};

// Everything within the limit; sort_by_distance() afterwards.
struct AllCollector {
  float limit;
  std::vector<Neighbor>& out;
  float bound() const { return limit; }
  std::size_t capacity() const { return static_cast<std::size_t>(-1); }
  void add(float d, std::uint32_t id) { out.push_back(Neighbor{id, d}); }
};

inline void sort_by_distance(std::vector<Neighbor>& v) {
  std::sort(v.begin(), v.end(), [](const Neighbor& a, const Neighbor& b) { return a.sq_dist < b.sq_dist; });
}

}  // namespace rescuemap::detail
