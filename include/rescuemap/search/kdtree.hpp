#pragma once
// Our kd-tree ("kdtree", the default backend), written for laser scans.
//
// Layout: a flat array of 16-byte nodes in depth-first order (the left child
// follows its parent, the right child's index is stored); the points are
// reordered into leaf order and stored as three float arrays (x, y, z: SoA) so a
// bucket leaf is a contiguous, vectorisable scan without index indirection.
// Splits: the median along the widest extent of the node's points; each inner
// node stores the gap [left max, right min] along its axis.
// Search: Arya & Mount's incremental distance (per-axis offsets to the nearest
// cell; "Algorithms for fast vector quantization", DCC 1993), started with the
// maximum distance as the bound, so whole subtrees beyond max_dist are never
// entered. Batches can warm-start each query from a hint (the "cached kd-tree"
// of Nüchter, Lingemann, Hertzberg 2007: the previous ICP correspondence), and
// by default from the previous query's answer, which pays on laser scans because
// consecutive points are neighbours along a scan line. What each idea gave is
// recorded in src/search/kdtree.cpp and docs/benchmarks.md.

#include <cstdint>
#include <span>
#include <vector>

#include "rescuemap/search/nn_index.hpp"

namespace rescuemap {

struct KdTreeParams {
  int leaf_size = 8;               // max points per bucket leaf, [1, 256]
  bool chain_hints = true;         // nearest_batch: start each query's bound from the previous answer
  bool sort_queries = false;       // nearest_batch: visit queries in Morton (z-order) order
  void validate() const;
};

class KdTree final : public NearestNeighborIndex {
 public:
  explicit KdTree(KdTreeParams params = {});

  std::string name() const override { return "kdtree"; }
  bool exact() const override { return true; }
  void build(std::span<const Point3f> points) override;  // copies the points
  std::size_t size() const override { return index_.size(); }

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
                            float max_dist, std::span<Neighbor> out, int threads) const;

  // Exact 1-NN with an initial bound: the best point p with d²(q, p) <= bound_sq;
  // `seed` (an index with d² == bound_sq, or kNone) is returned if nothing closer
  // exists. Used by nearest(), the batches and the incremental index.
  Neighbor nearest_bounded(const Point3f& q, float bound_sq, std::uint32_t seed) const;

  const KdTreeParams& params() const { return params_; }
  // The point with original index i (as given to build()).
  Point3f point(std::uint32_t i) const;

 private:
  struct Node {
    float lo_max;         // inner: max coordinate of the left child along dim
    float hi_min;         // inner: min coordinate of the right child along dim
    std::uint32_t link;   // inner: index of the right child; leaf: first slot
    std::uint32_t meta;   // bits 0-1: dim (3 = leaf); bits 2-31: leaf size
  };
  struct Item {
    float p[3];
    std::uint32_t idx;
  };
  std::uint32_t build_node(std::vector<Item>& items, std::uint32_t begin, std::uint32_t end, float* lo, float* hi);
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
  std::vector<float> xs_, ys_, zs_;          // points in leaf order
  std::vector<std::uint32_t> index_;         // slot -> original index
  std::vector<std::uint32_t> slot_of_;       // original index -> slot
  float box_lo_[3] = {0, 0, 0}, box_hi_[3] = {0, 0, 0};
  bool built_ = false;
};

}  // namespace rescuemap
