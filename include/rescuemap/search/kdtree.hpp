#pragma once
// Our kd-tree ("kdtree", the default backend), written for laser scans.
//
// Layout: a flat array of 16-byte nodes in depth-first order (the left child
// follows its parent, the right child's index is stored); the points are
// reordered into leaf order and stored in chunks of 16 slots as x[16] y[16]
// z[16] (SoA per chunk), each leaf padded to whole chunks, so a bucket leaf is
// a contiguous, branch-free vector scan without index indirection.
// Splits: along the widest side of the node's tight point box; large nodes at
// the box's midpoint (sliding midpoint, Maneewongvatana & Mount 1999: cuts fall
// into the empty space between scan lines and surfaces), nodes of a few leaves
// at the median rounded to whole leaves (full leaves, little padding); each
// inner node stores the gap [left max, right min] along its axis.
// Search: Arya & Mount's incremental distance (per-axis offsets to the nearest
// cell; "Algorithms for fast vector quantization", DCC 1993), started with the
// maximum distance as the bound, so whole subtrees beyond max_dist are never
// entered. A leaf chunk is tested with one vector compare against the bound
// (AVX-512 where the build targets it, else portable code with the same
// result). Batches can warm-start each query from a hint (the "cached kd-tree"
// of Nüchter, Lingemann, Hertzberg 2007: the previous ICP correspondence), and
// by default from the previous query's answer (consecutive points of a scan
// are neighbours along a scan line; measured neutral on 3dtk_dat, kept). The bottom-up start of
// the cached kd-tree (climb from the hint's leaf) is an option, off by default
// because it measured slower. What each idea gave is recorded in
// docs/history.md and docs/benchmarks.md.

#include <cstdint>
#include <span>
#include <vector>

#include "rescuemap/search/nn_index.hpp"

namespace rescuemap {

// Shape of a built tree (tests, benchmarks).
struct KdTreeStats {
  std::size_t leaves = 0;
  std::size_t max_leaf_points = 0;  // most points any leaf scan visits
  std::size_t collapsed = 0;        // points kept only as duplicates of a collapsed leaf's point
};

struct KdTreeParams {
  // Max points per bucket leaf, [1, 256]. 64: with the vector leaf scan, 1-NN on every cloud
  // of docs/benchmarks.md ("kd-tree against nanoflann on every cloud") is as fast or faster
  // than at 32 (the simulated 32-ring LiDAR pair 1.10x -> 1.23x nanoflann), radius too.
  int leaf_size = 64;
  // Nodes of more than median_below_leaves * leaf_size points split at the tight box's
  // midpoint, smaller ones at the leaf-rounded median; 0 = midpoint everywhere, a huge
  // value = median everywhere (the rule before issue 13). 4: measured 1.5x -> 2.0x on
  // 3dtk_dat 001->002, neutral on the other clouds (docs/benchmarks.md); 1-16 within noise.
  int median_below_leaves = 4;
  bool chain_hints = true;         // nearest_batch: start each query's bound from the previous answer
  bool sort_queries = false;       // nearest_batch: visit queries in Morton (z-order) order
  bool start_at_hint_leaf = false;  // hinted/chained queries climb from the hint's leaf (cached kd-tree); measured slower
  void validate() const;
};

// The tree for k-NN neighbourhoods (normals, covariances; k = 10-20): a k-NN ball crosses
// several leaves, and 16-point leaves scan fewer points outside it than the 1-NN default of
// 64. With it GICP with per-call covariances ran 12-15 % faster on the simulated LiDAR pairs
// and the demo's point-to-plane mapping (target normals per registration) ~4 % faster
// (docs/benchmarks.md, "GICP and point-to-point against Open3D").
inline KdTreeParams knn_tree_params() {
  KdTreeParams p;
  p.leaf_size = 16;
  return p;
}

class KdTree final : public NearestNeighborIndex {
 public:
  static constexpr std::uint32_t kChunk = 16;  // leaf slots per vector chunk (16 floats: one AVX-512 / two AVX2 registers)
  explicit KdTree(KdTreeParams params = {});

  std::string name() const override { return "kdtree"; }
  bool exact() const override { return true; }
  void build(std::span<const Point3f> points) override;  // copies the points
  std::size_t size() const override { return slot_of_.size(); }

  Neighbor nearest(const Point3f& query, float max_dist) const override;
  void knn(const Point3f& query, std::size_t k, float max_dist, std::vector<Neighbor>& out) const override;
  void radius(const Point3f& query, float radius, std::size_t max_results,
              std::vector<Neighbor>& out) const override;
  void nearest_batch(std::span<const Point3f> queries, float max_dist, std::span<Neighbor> out,
                     int threads) const override;

  // Warm-started batch: hints[i] is an index (e.g. last ICP iteration's
  // correspondence of query i) or Neighbor::kNone. The hint's distance becomes the
  // initial bound, so the answer stays exact; a good hint only prunes more.
  void nearest_batch_hinted(std::span<const Point3f> queries, std::span<const std::uint32_t> hints,
                            float max_dist, std::span<Neighbor> out, int threads) const override;

  // Exact 1-NN with an initial bound: the best point p with d²(q, p) <= bound_sq;
  // `seed` (an index with d² == bound_sq, or kNone) is returned if nothing closer
  // exists. Used by nearest(), the batches and the incremental index.
  Neighbor nearest_bounded(const Point3f& q, float bound_sq, std::uint32_t seed) const;

  const KdTreeParams& params() const { return params_; }
  KdTreeStats stats() const;
  // The point with original index i (as given to build()).
  Point3f point(std::uint32_t i) const;

 private:
  struct Node {
    float lo_max;         // inner: max coordinate of the left child along dim; leaf: bits of the first
                          // duplicate slot (see dup_indices_)
    float hi_min;         // inner: min coordinate of the right child along dim; leaf: bits of the
                          // number of duplicates of the leaf's one point (0 for an ordinary leaf)
    std::uint32_t link;   // inner: index of the right child; leaf: first slot
    std::uint32_t meta;   // bits 0-1: dim (3 = leaf); bits 2-31: leaf size
  };
  struct Item {
    float p[3];
    std::uint32_t idx;
  };
  // The cell of a node (the root box narrowed by the gaps above it, or the
  // node's tightened point box) and its parent: what the bottom-up start of
  // the cached kd-tree needs. Never touched by a top-down search.
  struct Cell {
    float lo[3];
    float hi[3];
    std::uint32_t parent;
  };
  std::uint32_t build_node(std::vector<Item>& items, std::uint32_t begin, std::uint32_t end, float* lo, float* hi,
                           std::uint32_t parent);
  std::uint32_t start_node(const float* q, float bound, std::uint32_t seed_slot) const;
  void scan_leaf(const Node& n, const float* q, float& best, std::uint32_t& best_slot) const;
  Neighbor search_from(const float* q, std::uint32_t start, float bound, std::uint32_t seed_slot) const;
  void check(const Point3f& q) const;
  void search_nn(std::uint32_t node, float rd, float* off, const float* q, float& best,
                 std::uint32_t& best_slot) const;
  template <typename Collect>
  void search_collect(std::uint32_t node, float rd, float* off, const float* q, Collect& c) const;
  float root_distance(const float* q, float* off) const;
  void run_batch(std::span<const Point3f> queries, const std::uint32_t* hints, float max_dist,
                 std::span<Neighbor> out, int threads) const;

  KdTreeParams params_;
  std::vector<Node> nodes_;
  std::vector<Cell> cells_;                  // per node, for the bottom-up start
  std::vector<std::uint32_t> leaf_of_;       // slot -> its leaf node (padding slots: unused)
  // Points in leaf order, each leaf padded to a multiple of kChunk slots, stored
  // as chunks of kChunk slots laid out x[16] y[16] z[16] (192 bytes: a leaf's
  // coordinates are one contiguous run instead of three separate arrays' lines).
  std::vector<float> pts_;
  float px(std::uint32_t s) const { return pts_[3 * (s & ~(kChunk - 1)) + s % kChunk]; }
  float py(std::uint32_t s) const { return pts_[3 * (s & ~(kChunk - 1)) + kChunk + s % kChunk]; }
  float pz(std::uint32_t s) const { return pts_[3 * (s & ~(kChunk - 1)) + 2 * kChunk + s % kChunk]; }
  std::vector<std::uint32_t> index_;         // slot -> original index (kNone for padding)
  std::vector<std::uint32_t> slot_of_;       // original index -> slot (duplicates: their representative's)
  // Leaves of more than leaf_size identical points (invalid returns stacked at
  // (0, 0, 0)) keep one point; the others' original indices are collected here
  // during the build and get "virtual" slots after the real ones in index_.
  std::vector<std::uint32_t> dup_indices_;
  float box_lo_[3] = {0, 0, 0}, box_hi_[3] = {0, 0, 0};
  bool built_ = false;
};

}  // namespace rescuemap
