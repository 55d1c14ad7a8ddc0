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
// their own, which stays in cache). d_min bounds the point density of the map.
//
// Data structure: a hash grid with cell edge 2·d_min. The ball of radius d_min
// around a query then overlaps at most 2 cells per axis, so one test reads 8
// cells (instead of 27 with edge d_min). Cells are kept in an open-addressing
// table (linear probing, power-of-two capacity, load <= 1/2, behind a small
// occupancy filter) mapping a packed cell key to the cell's points, stored contiguously in 64-byte buckets of five
// (points() keeps a second copy in insertion order). The thesis's version
// (radius search + removal in a static ANN tree) was "far too slow"; this one is
// O(1) per point and never rebuilds.
//
// Real time for EVERY insert, not only on average (issue 5: 100k points into a
// 5M-point map in < 100 ms), so an insert never copies or re-touches the whole
// map: the arrays live in their own memory mappings that grow with mremap
// (MappedArray, 2 MiB pages advised), the cell table doubles incrementally (a
// few old slots moved per new cell, while both tables answer lookups), cells
// hold their points in 64-byte buckets (re-observed surface costs one probe and
// one bucket), the slot is the low bits of core's mixing hash, an occupancy
// filter (4 bits per slot, cache-resident) proves most empty cells empty without
// touching the table, the next queries' slots and buckets are prefetched, and
// the serial phase's scratch is kept between inserts. What each of these gave
// on bench_sparse_map is in docs/history.md.

#include <cstddef>
#include <cstdint>
#include <cstring>
#include <memory>
#include <new>
#include <span>
#include <type_traits>
#include <vector>

#include "rescuemap/core/mapped_array.hpp"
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
  std::span<const Point3f> points() const { return {points_.data(), points_.size()}; }

  // Inserts one scan (points in the map frame) with the semantics above.
  // `threads` >= 1 parallelises the query phase; the result is identical for
  // every thread count. Non-finite points are never added. With `joined`, it receives
  // the index in `scan` of each added point, in the order they were added (what a
  // caller needs to carry per-point attributes, e.g. GICP covariances, along).
  SparseInsertResult insert(std::span<const Point3f> scan, int threads = 1,
                            std::vector<std::uint32_t>* joined = nullptr);
  // Appends points without the density test (used when the map is disabled or
  // when rebuilding from already-sparse points); slots and buckets prefetched ahead.
  void append_unchecked(std::span<const Point3f> points);
  // Replaces the contents with `points`, without the density test, in the memory the
  // map already holds: what a loop closure needs when every map point moves with its
  // scan (MapStore::move_points). The moved points fill about as many cells as before,
  // so the table is sized once for them (no doubling while filling, no fresh pages).
  // Same result as clear() then append_unchecked(points); `points` must not alias
  // points() (InvalidArgument).
  void replace_unchecked(std::span<const Point3f> points);

  // True if some map point lies strictly closer than min_dist to p.
  bool has_point_within_min_dist(const Point3f& p) const;

  void clear();

  // Introspection for tests and benchmarks: occupied cells, table capacity, and
  // whether an incremental doubling of the table is in progress.
  std::size_t cell_count() const { return cells_; }
  std::size_t table_capacity() const { return slots_.size(); }
  bool table_migrating() const { return !old_slots_.empty(); }

 private:
  using Key = std::uint64_t;
  static constexpr std::uint32_t kEmpty = 0xffffffffu;
  // Hash table slot: tag = cell key + 1 (0 = free, so fresh zero pages are an
  // empty table), the cell's newest bucket and its point count; four slots per cache line.
  struct Slot {
    std::uint64_t tag;
    std::uint32_t head;
    std::uint32_t count;
  };
  // A cell's points are stored contiguously, five to a cache line: the newest
  // bucket holds 1-5 of them, older ones (reached by `next`) 5 each. One probe
  // and one bucket answer a query on re-observed surface, where a list of point
  // indices cost one cache miss per point and per link.
  struct alignas(64) Bucket {
    float xyz[15];
    std::uint32_t next;
  };
  static constexpr std::uint32_t kPerBucket = 5;
  // Scratch of the serial phase, kept between inserts (its pages stay mapped and
  // warm); a copy of the map starts with none.
  struct Scratch {
    Scratch() = default;
    Scratch(const Scratch&) {}
    Scratch& operator=(const Scratch&) { return *this; }
    Scratch(Scratch&&) noexcept = default;
    Scratch& operator=(Scratch&&) noexcept = default;
    std::vector<std::uint8_t> keep;
    MappedArray<Slot> slots;      // the grid of this scan's joined points
    MappedArray<Bucket> buckets;
  };

  Key key_of(const Point3f& p) const;
  const Slot* find(Key key) const;   // nullptr if the cell has no points
  void prefetch(Key key) const;
  Slot& find_or_insert(Key key);
  void add_point(const Point3f& p);  // appends to points_ and to its cell
  void migrate(std::size_t n_slots);
  // True if one of the (at most 8) cells a ball of radius d_min around p touches
  // holds a point closer than d_min; slot_of(key) gives the cell's slot or nullptr.
  template <typename SlotOf>
  bool any_within(const Point3f& p, SlotOf&& slot_of, const MappedArray<Bucket>& buckets) const;
  void prefetch_ball(const Point3f& p) const;
  void prefetch_own_bucket(const Point3f& p) const;
  bool near_map_point(const Point3f& p) const;

  double min_dist_;
  float min_dist_sq_;
  double inv_cell_;  // 1 / (2·d_min)
  MappedArray<Point3f> points_;      // insertion order (points())
  MappedArray<Bucket> buckets_;      // the same points, by cell
  MappedArray<Slot> slots_;          // the table (the new one while migrating)
  MappedArray<Slot> old_slots_;      // the half-size table being drained; empty if none
  // Occupancy filter in front of the table (a few MB, cache-resident): one bit
  // per cell, so a probe of an empty cell (8 per point on new surface) rarely
  // reaches the table. While the table doubles, filter_ covers every cell and
  // new_filter_ (sized for the new table) is filled alongside.
  MappedArray<std::uint64_t> filter_;
  MappedArray<std::uint64_t> new_filter_;
  std::size_t cursor_ = 0;                   // old_slots_[0, cursor_) are copied to slots_
  std::size_t credit_ = 0;                   // slots the migration owes (4 per new cell)
  std::size_t cells_ = 0;
  Scratch scratch_;
};

}  // namespace rescuemap
