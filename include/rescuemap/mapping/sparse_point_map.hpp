#pragma once
// The sparse point map of Holz & Behnke (2010), SYSTEM.md §6:
//
//   M_i = M_{i-1} ∪ { d ∈ D_i | no m ∈ M_{i-1} with ‖d − m‖ < d_min }, where the
//   scan's points are taken in order and each one that joins is part of the map
//   for the ones after it (so two points of one scan closer than d_min never both join).
//
// Exact semantics, so every pair of map points is at least d_min apart. One
// insert is a read-only parallel test against M_{i-1} (a point that fails it can
// only fail the full test), then a serial pass in scan order that tests the
// survivors against the points this scan added so far (in a small grid of
// their own, which stays in cache). d_min bounds the point
// density of the map.
//
// Data structure: a hash grid with cell edge 2·d_min. The ball of radius d_min
// around a query then overlaps at most 2 cells per axis, so one test reads 8
// cells (instead of 27 with edge d_min). Cells are kept in an open-addressing
// table (linear probing, power-of-two capacity) mapping a packed cell key to the
// head of an intrusive singly linked list of point indices. The thesis's version
// (radius search + removal in a static ANN tree) was "far too slow"; this one is
// O(1) per point and never rebuilds.

#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

#include "rescuemap/core/point_cloud.hpp"

namespace rescuemap {

struct SparseMapParams {
  bool enabled = true;      // false: the map keeps every registered point
  double min_dist = 0.01;   // m, d_min (thesis minDist = 10 mm)
  void validate() const;    // min_dist in [1e-4, 10]
};

struct SparseInsertResult {
  std::size_t offered = 0;   // points in the scan
  std::size_t added = 0;     // points that joined the map
  std::size_t first_index = 0;  // index of the first added point in points()
};

class SparsePointMap {
 public:
  explicit SparsePointMap(double min_dist);

  double min_dist() const { return min_dist_; }
  std::size_t size() const { return points_.size(); }
  std::span<const Point3f> points() const { return points_; }

  // Inserts one scan (points in the map frame) with the semantics above.
  // `threads` >= 1 parallelises the query phase; the result is identical for
  // every thread count. Non-finite points are never added.
  SparseInsertResult insert(std::span<const Point3f> scan, int threads = 1);
  // Appends points without the density test (used when the map is disabled or
  // when rebuilding from already-sparse points).
  void append_unchecked(std::span<const Point3f> points);

  // True if some map point lies strictly closer than min_dist to p.
  bool has_point_within_min_dist(const Point3f& p) const;

  void clear();

 private:
  using Key = std::uint64_t;
  static constexpr std::uint32_t kEmpty = 0xffffffffu;

  Key key_of(const Point3f& p) const;
  std::uint32_t head(Key key) const;     // kEmpty if the cell has no points
  void push(Key key, std::uint32_t point_index);
  void grow();
  // True if accept_list(head of a cell's list) is true for one of the (at most 8) cells a
  // ball of radius d_min around p touches.
  template <typename Accept>
  bool any_within(const Point3f& p, Accept&& accept_list) const;

  double min_dist_;
  float min_dist_sq_;
  double inv_cell_;  // 1 / (2·d_min)
  std::vector<Point3f> points_;
  std::vector<std::uint32_t> next_;     // intrusive list: next point in the same cell
  // Hash table slot: the cell key (kEmptyKey = free) and the head of its point list,
  // side by side so one probe is one cache line.
  struct Slot {
    Key key;
    std::uint32_t head;
  };
  std::vector<Slot> slots_;
  std::size_t cells_ = 0;
};

}  // namespace rescuemap
