#pragma once
// The nearest-neighbour search interface (the thesis's NNFinder, §3).
//
// Semantics shared by every backend:
//  * "within max_dist" means ‖q − p‖ <= max_dist (inclusive). max_dist may be
//    +infinity (unbounded).
//  * nearest(): the closest point within max_dist, or a Neighbor with
//    found() == false. Ties may return either index; the distance is exact for
//    exact backends.
//  * knn(): up to k closest points within max_dist, sorted by ascending distance.
//  * radius(): all points within radius, sorted by ascending distance; with
//    max_results > 0 only the max_results closest (the thesis's
//    maxRemovedNeighbors cap).
//  * Errors: build() over an empty set and queries with a non-finite coordinate
//    throw InvalidArgument. A query before build() throws std::logic_error.
//
// Thread-safety contract: build() is not thread-safe. After build() returns,
// every const member function may be called concurrently from any number of
// threads (no mutable state is touched by queries). Batch queries take an
// explicit thread count; nothing in this layer reads a global thread setting.
//
// Virtual calls happen once per query or once per batch; the per-point work of
// each backend sits behind the batch call in non-virtual code (policy inside,
// interface at the edge).

#include <cstddef>
#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "rescuemap/core/point_cloud.hpp"
#include "rescuemap/search/neighbor.hpp"

namespace rescuemap {

class NearestNeighborIndex {
 public:
  virtual ~NearestNeighborIndex() = default;

  // Short backend name as used on the command line ("kdtree", "nanoflann", ...).
  virtual std::string name() const = 0;
  // False for approximate backends (randomised FLANN): results may miss the true neighbour.
  virtual bool exact() const = 0;

  // Builds over a copy of (or a view on) the points; the caller keeps `points`
  // alive and unchanged while the index is used if the backend documents a view.
  virtual void build(std::span<const Point3f> points) = 0;
  virtual std::size_t size() const = 0;

  virtual Neighbor nearest(const Point3f& query, float max_dist) const = 0;
  virtual void knn(const Point3f& query, std::size_t k, float max_dist, std::vector<Neighbor>& out) const = 0;
  virtual void radius(const Point3f& query, float radius, std::size_t max_results,
                      std::vector<Neighbor>& out) const = 0;

  // 1-NN for every query; out.size() must equal queries.size(). threads >= 1.
  // The default splits the queries into fixed blocks over TBB and calls nearest();
  // backends override it with a faster loop. The result does not depend on threads.
  virtual void nearest_batch(std::span<const Point3f> queries, float max_dist, std::span<Neighbor> out,
                             int threads) const;
  // Warm-started batch (the "cached kd-tree" of Nüchter et al. 2007): hints[i] is
  // a point index (e.g. query i's correspondence in the previous ICP iteration)
  // or Neighbor::kNone; hints.size() must equal queries.size(). The answer is
  // exactly nearest_batch's: a good hint only prunes more. The default ignores
  // the hints; KdTree and IncrementalIndex use them.
  virtual void nearest_batch_hinted(std::span<const Point3f> queries, std::span<const std::uint32_t> hints,
                                    float max_dist, std::span<Neighbor> out, int threads) const;
};

}  // namespace rescuemap
