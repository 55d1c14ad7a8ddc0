#pragma once
// An index that grows: points are added without rebuilding what exists (the
// metascan and the sparse point map add one scan at a time).
//
// Structure: a voxel hash on top (as kiss-icp's VoxelHashMap, Vizzo et al.
// 2023, but exact) and, inside every cell, a small kd-tree that grows by leaf
// splits (the bucket kd-tree of ikd-tree, Cai et al. 2021, without its
// rebalancing; the leaf blocks of i-Octree, Zhu et al. 2024). Space is cut into
// cubic cells of edge cell_size; an open-addressing hash table maps a cell's
// integer coordinates to its slot. A cell's points sit in leaf blocks of 64
// slots (chunks of x[16] y[16] z[16], unused slots at +inf so the 1-NN scan is
// branch-free vector code, as src/search/kdtree.cpp's leaves). A full leaf
// splits at the midpoint of its region (the cell halved on the way down) along
// the widest side of its points' box; every inner node keeps the tight boxes of
// both children. So the structure is density-adaptive: a revisited cell with
// thousands of points is a deeper tree of small leaves, not one long scan.
// add() is one hash probe and one descent per point (O(batch * depth)); a leaf
// split touches at most 65 points; nothing else moves: no re-sorting of the
// touched cells, no rebalancing, and storage is paged (nodes, blocks, cells in
// fixed pages: growth never copies them). The points() array (contiguous by
// contract) grows with mremap, which moves page tables, not bytes; the hash
// table doubles when half full, rehashing the cells only (tens of thousands,
// not the points). All of it sits in memory mapped with MADV_HUGEPAGE (2 MB
// pages): on the development VM a 4 KB page fault costs ~17 us, so fresh
// memory, not computation, was most of the cost of an add (see
// docs/history.md). An index holds at least ~12 MB of such
// pages (one page per pool), so it suits maps, not many tiny point sets.
//
// Search (exact for every max_dist, also +inf): the query's own cell first;
// then, for a bounded query whose bound's box meets at most 64 cells, those
// cells; otherwise the cells are visited in rings of growing Chebyshev distance
// around the query's cell; ring k can only hold points at least the distance
// from q to the faces of the (2k-1)^3 block inside it, so the walk stops as
// soon as that bound exceeds the best distance found (or the ring leaves the
// occupied cells' box). Inside a cell, the tree is searched nearer child first,
// a child only if its tight box is within the current bound. The cell size
// couples to the query distance only through speed.
//
// Coordinates must satisfy |x| / cell_size < 2^20 (+-104 km at 0.1 m cells);
// add() refuses points beyond that.
//
// Thread safety: add()/build() are not thread-safe; const queries are (as in
// the interface), but not concurrently with add().

#include <cstdint>
#include <memory>
#include <span>
#include <vector>

#include "rescuemap/search/nn_index.hpp"

namespace rescuemap {

struct IncrementalIndexParams {
  double cell_size = 0.2;   // m, edge of a hash cell, [1e-4, 1e4] (sweep: docs/history.md)
  int leaf_size = 64;       // points in a leaf before it splits, [1, 256]; leaf blocks hold 64: min(leaf_size, 64)
  bool chain_hints = true;  // nearest_batch: bound from the previous query's answer
  void validate() const;
};

class IncrementalIndex final : public NearestNeighborIndex {  // name() == "incremental"
 public:
  explicit IncrementalIndex(IncrementalIndexParams params = {});
  ~IncrementalIndex() override;
  IncrementalIndex(IncrementalIndex&&) noexcept;
  IncrementalIndex& operator=(IncrementalIndex&&) noexcept;

  std::string name() const override { return "incremental"; }
  bool exact() const override { return true; }
  // build(points) = clear + add(points); an empty set throws as for every backend.
  void build(std::span<const Point3f> points) override;
  std::size_t size() const override { return size_; }

  void add(std::span<const Point3f> points);  // appends; indices continue from size()
  std::span<const Point3f> points() const { return {points_, size_}; }  // insertion order
  void clear();

  Neighbor nearest(const Point3f& query, float max_dist) const override;
  void knn(const Point3f& query, std::size_t k, float max_dist, std::vector<Neighbor>& out) const override;
  void radius(const Point3f& query, float radius, std::size_t max_results,
              std::vector<Neighbor>& out) const override;
  void nearest_batch(std::span<const Point3f> queries, float max_dist, std::span<Neighbor> out,
                     int threads) const override;
  // Warm-started batch, as KdTree::nearest_batch_hinted: hints[i] is an index
  // (e.g. the last ICP iteration's correspondence of query i) or
  // Neighbor::kNone; the hint's distance is the starting bound, so the answer
  // stays exact. Out-of-range hints are ignored.
  void nearest_batch_hinted(std::span<const Point3f> queries, std::span<const std::uint32_t> hints,
                            float max_dist, std::span<Neighbor> out, int threads) const override;

  const IncrementalIndexParams& params() const { return params_; }
  // Statistics (tests, benchmark): occupied cells, the most points in one cell,
  // leaves (blocks in use) and the deepest leaf below its cell (root = depth 1).
  std::size_t cell_count() const;
  std::size_t max_cell_points() const;
  std::size_t leaf_count() const;
  std::size_t depth() const;

 private:
  struct Storage;  // paged nodes, leaf blocks, cells and the hash table (incremental_index.cpp)
  template <typename Collect>
  void search(const float* q, Collect& c) const;
  void run_batch(std::span<const Point3f> queries, const std::uint32_t* hints, float max_dist,
                 std::span<Neighbor> out, int threads) const;
  void check(const Point3f& q) const;

  IncrementalIndexParams params_;
  float cell_ = 0.2F, inv_cell_ = 5.0F;
  const Point3f* points_ = nullptr;  // st_'s point array (moves only when it grows)
  std::size_t size_ = 0;
  std::unique_ptr<Storage> st_;
};

}  // namespace rescuemap
