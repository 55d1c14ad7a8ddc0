#include "rescuemap/search/backends/brute_force.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "rescuemap/core/error.hpp"
#include "rescuemap/search/detail/checks.hpp"
#include "rescuemap/search/distance.hpp"

namespace rescuemap {

void BruteForceIndex::build(std::span<const Point3f> points) {
  detail::check_build_input("brute", points);
  points_.assign(points.begin(), points.end());
  built_ = true;
}

void BruteForceIndex::check_query(const Point3f& q) const {
  detail::check_query("brute", built_, q);
}

Neighbor BruteForceIndex::nearest(const Point3f& q, float max_dist) const {
  check_query(q);
  Neighbor best;
  detail::check_distance("brute", "max_dist", max_dist);
  const float limit = squared_limit(max_dist);
  for (std::size_t i = 0; i < points_.size(); ++i) {
    const float d = squared_distance(q, points_[i]);
    if (d <= limit && d < best.sq_dist) best = {static_cast<std::uint32_t>(i), d};
  }
  return best;
}

void BruteForceIndex::knn(const Point3f& q, std::size_t k, float max_dist, std::vector<Neighbor>& out) const {
  check_query(q);
  out.clear();
  detail::check_distance("brute", "max_dist", max_dist);
  const float limit = squared_limit(max_dist);
  for (std::size_t i = 0; i < points_.size(); ++i) {
    const float d = squared_distance(q, points_[i]);
    if (d <= limit) out.push_back({static_cast<std::uint32_t>(i), d});
  }
  const std::size_t n = std::min(k, out.size());
  auto by_dist = [](const Neighbor& a, const Neighbor& b) {
    return a.sq_dist < b.sq_dist || (a.sq_dist == b.sq_dist && a.index < b.index);
  };
  // Stable order for ties (lower index first) so that the oracle is deterministic.
  std::partial_sort(out.begin(), out.begin() + static_cast<std::ptrdiff_t>(n), out.end(), by_dist);
  out.resize(n);
}

void BruteForceIndex::radius(const Point3f& q, float r, std::size_t max_results, std::vector<Neighbor>& out) const {
  detail::check_distance("brute", "radius", r);
  knn(q, max_results == 0 ? points_.size() : max_results, r, out);
}

}  // namespace rescuemap
