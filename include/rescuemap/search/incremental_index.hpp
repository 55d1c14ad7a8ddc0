#pragma once
// An index that grows: points are added without rebuilding what exists (the
// metascan and the sparse point map add one scan at a time).
//
// Structure: a kd-tree whose leaves are buckets. add() sends each new point down
// the existing splits to its leaf and appends it there; afterwards every leaf
// that grew past max_leaf is replaced by a balanced subtree over its points
// (median splits). Splits are planes ("x_dim < cut" left, ">= cut" right), so
// every point always lies in its cell whatever was added later, and the search
// (Arya & Mount's incremental distance, pruned by max_dist from the root) stays
// exact. Cost of add(): one descent per new point plus rebuilding only the
// leaves it touched; nothing else moves. A robot driving into new space grows
// the tree at the border leaves, each batch as a balanced subtree, so depth
// grows by O(log batch) per scan at worst; a subtree whose children hold more
// than 3/4 of its points each way is rebuilt (the scapegoat-tree rule of
// Galperin & Rivest 1993, alpha = 3/4), which keeps the depth O(log n).
//
// Thread safety: add()/build() are not thread-safe; const queries are (as in
// the interface), but not concurrently with add().

#include <cstdint>
#include <span>
#include <vector>

#include "rescuemap/search/nn_index.hpp"

namespace rescuemap {

struct IncrementalIndexParams {
  int leaf_size = 12;   // target points per leaf after a split, [1, 256]
  int max_leaf = 48;    // a leaf that grows past this is split, [leaf_size, 4096]
  bool chain_hints = true;  // nearest_batch: bound from the previous query's answer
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

  // Tree statistics (for tests and the benchmark).
  std::size_t leaf_count() const;
  std::size_t depth() const;

 private:
  static constexpr std::uint32_t kLeaf = 3;
  struct Node {
    float cut = 0;
    std::uint32_t dim = kLeaf;  // 0..2 split axis, kLeaf for a leaf
    std::uint32_t left = 0;     // inner: children; leaf: `left` is the bucket number
    std::uint32_t right = 0;
    std::uint32_t count = 0;    // inner: points below (leaves: the bucket's size)
  };
  struct Bucket {
    std::vector<float> x, y, z;
    std::vector<std::uint32_t> idx;
    std::size_t size() const { return idx.size(); }
    void push(const Point3f& p, std::uint32_t i) {
      x.push_back(p.x());
      y.push_back(p.y());
      z.push_back(p.z());
      idx.push_back(i);
    }
  };
  void split_leaf(std::uint32_t node);
  std::uint32_t count_of(std::uint32_t node) const;
  void rebalance(std::uint32_t node);
  void gather(std::uint32_t node, Bucket& into);
  std::uint32_t new_node(const Node& n);
  std::uint32_t new_bucket(Bucket&& b);
  Neighbor nearest_bounded(const float* q, float bound_sq, std::uint32_t seed) const;
  void search_nn(std::uint32_t node, float rd, float* off, const float* q, float& best,
                 std::uint32_t& best_idx) const;
  template <typename Collect>
  void search_collect(std::uint32_t node, float rd, float* off, const float* q, Collect& c) const;
  float root_distance(const float* q, float* off) const;
  void check(const Point3f& q) const;

  IncrementalIndexParams params_;
  std::vector<Point3f> points_;
  std::vector<Node> nodes_;
  std::vector<Bucket> buckets_;
  std::vector<std::uint32_t> free_nodes_, free_buckets_;  // reused after a subtree rebuild
  float box_lo_[3] = {0, 0, 0}, box_hi_[3] = {0, 0, 0};
};

}  // namespace rescuemap
