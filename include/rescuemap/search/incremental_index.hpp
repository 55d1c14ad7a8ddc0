#pragma once
// An index that grows: points are added without rebuilding what exists (the
// metascan and the sparse point map add one scan at a time).
//
// Structure: a voxel hash (as kiss-icp's VoxelHashMap, Vizzo et al. 2023, but
// exact). Space is cut into cubic cells of edge cell_size; an open-addressing
// hash table maps a cell's integer coordinates to its slot. Each cell keeps its
// points as contiguous float arrays (SoA), sorted by sub-cell (a sub_cells³
// grid inside the cell), with the tight box of every non-empty sub-cell.
// add() appends each point to its cell (one hash probe) and afterwards re-sorts
// only the cells that grew (a counting sort): O(batch + points of the touched
// cells), nothing else moves, and there is no rebalancing.
//
// Search (exact for every max_dist, also +inf): the cells are visited in rings
// of growing Chebyshev distance around the query's cell; ring k can only hold
// points at least the distance from q to the faces of the (2k−1)³ block inside
// it, so the walk stops as soon as that bound exceeds the best distance found
// (or the ring leaves the occupied cells' box). Inside a cell, a sub-cell is
// scanned only if its box is within the current bound. So the cell size
// couples to the query distance only through speed: a query whose max_dist is
// at most cell_size touches at most the 27 cells around it; a larger max_dist
// (or an unbounded one) walks more rings and stays exact.
//
// Coordinates must satisfy |x| / cell_size < 2^20 (±104 km at 0.1 m cells);
// add() refuses points beyond that.
//
// Thread safety: add()/build() are not thread-safe; const queries are (as in
// the interface), but not concurrently with add().

#include <cstdint>
#include <span>
#include <vector>

#include "rescuemap/search/nn_index.hpp"

namespace rescuemap {

struct IncrementalIndexParams {
  double cell_size = 0.1;   // m, edge of a hash cell, [1e-4, 1e4]; ~ the usual query max_dist is fastest
  int sub_cells = 2;        // sub-cells per cell edge, [1, 16] (sweep: docs/benchmarks.md)
  bool chain_hints = true;  // nearest_batch: bound from the previous query's answer
  // Kept for source compatibility with the kd-tree version (factory, callers);
  // validated but not used by the voxel hash.
  int leaf_size = 12;   // [1, 256]
  int max_leaf = 48;    // [leaf_size, 4096]
  void validate() const;
};

class IncrementalIndex final : public NearestNeighborIndex {  // name() == "incremental"
 public:
  explicit IncrementalIndex(IncrementalIndexParams params = {});

  std::string name() const override { return "incremental"; }
  bool exact() const override { return true; }
  // build(points) = clear + add(points); an empty set throws as for every backend.
  void build(std::span<const Point3f> points) override;
  std::size_t size() const override { return points_.size(); }

  void add(std::span<const Point3f> points);  // appends; indices continue from size()
  std::span<const Point3f> points() const { return points_; }  // insertion order
  void clear();

  Neighbor nearest(const Point3f& query, float max_dist) const override;
  void knn(const Point3f& query, std::size_t k, float max_dist, std::vector<Neighbor>& out) const override;
  void radius(const Point3f& query, float radius, std::size_t max_results,
              std::vector<Neighbor>& out) const override;
  void nearest_batch(std::span<const Point3f> queries, float max_dist, std::span<Neighbor> out,
                     int threads) const override;

  const IncrementalIndexParams& params() const { return params_; }
  // Statistics (tests, benchmark): occupied cells, and the most points in one cell.
  std::size_t cell_count() const { return cells_.size(); }
  std::size_t max_cell_points() const;
  // Compatibility with the kd-tree version: leaf_count() = cell_count(); depth() = 1 (flat).
  std::size_t leaf_count() const { return cell_count(); }
  std::size_t depth() const { return cells_.empty() ? 0 : 1; }

 private:
  struct Sub {  // one non-empty sub-cell: slots [begin, end) of its cell, tight box
    float lo[3];
    float hi[3];
    std::uint32_t begin;
    std::uint32_t end;
  };
  struct Cell {
    std::int32_t c[3];  // integer cell coordinates
    std::vector<float> x, y, z;
    std::vector<std::uint32_t> idx;
    std::vector<Sub> subs;
    std::uint32_t sorted = 0;  // points [0, sorted) are in sub-cell order; the rest were appended since
  };
  void rehash(std::size_t capacity);
  std::uint32_t find(std::int64_t key) const;  // cell slot or kNone
  std::uint32_t find_or_insert(std::int64_t key, const std::int32_t* c);
  void sort_cell(Cell& cell);
  void cell_of(const float* p, std::int32_t* c) const;
  template <typename Collect>
  void search(const float* q, Collect& c) const;
  void check(const Point3f& q) const;

  IncrementalIndexParams params_;
  float cell_ = 0.1F, inv_cell_ = 10.0F;
  std::vector<Point3f> points_;
  std::vector<Cell> cells_;
  std::vector<std::int64_t> keys_;    // hash table: packed cell coordinates (kEmpty = free)
  std::vector<std::uint32_t> slots_;  // hash table: index into cells_
  std::int32_t occ_lo_[3] = {0, 0, 0}, occ_hi_[3] = {0, 0, 0};  // box of the occupied cells
  float margin_ = 0;  // m, slack on cell faces for the rounding of floor(p / cell_size)
  std::vector<std::uint32_t> scratch_count_;  // sort_cell's buffers (reused, not thread-safe like add())
  std::vector<float> scratch_f_;
  std::vector<std::uint32_t> scratch_u_, scratch_idx_, scratch_pos_, scratch_dirty_;
};

}  // namespace rescuemap
