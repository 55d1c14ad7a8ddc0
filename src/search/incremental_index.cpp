#include "rescuemap/search/incremental_index.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include "rescuemap/core/error.hpp"
#include "rescuemap/search/detail/checks.hpp"
#include "rescuemap/search/detail/collectors.hpp"
#include "rescuemap/search/distance.hpp"

namespace rescuemap {

namespace {
constexpr std::size_t kBatchBlock = 256;
}

void IncrementalIndexParams::validate() const {
  require_in_range("incremental.leaf_size", leaf_size, 1, 256);
  require_in_range("incremental.max_leaf", max_leaf, leaf_size, 4096);
}

IncrementalIndex::IncrementalIndex(IncrementalIndexParams params) : params_(params) { params_.validate(); }

void IncrementalIndex::clear() {
  points_.clear();
  nodes_.clear();
  buckets_.clear();
  free_nodes_.clear();
  free_buckets_.clear();
}

void IncrementalIndex::build(std::span<const Point3f> points) {
  detail::check_build_input("incremental", points);
  clear();
  add(points);
}

void IncrementalIndex::add(std::span<const Point3f> points) {
  if (points.empty()) return;
  if (points_.size() + points.size() >= Neighbor::kNone)
    throw InvalidArgument("incremental: too many points for 32-bit indices");
  for (std::size_t i = 0; i < points.size(); ++i)
    if (!points[i].allFinite())
      throw InvalidArgument("incremental: added point " + std::to_string(i) + " has a non-finite coordinate");
  if (nodes_.empty()) {
    nodes_.push_back(Node{0, kLeaf, 0, 0, 0});
    buckets_.emplace_back();
    for (int d = 0; d < 3; ++d) {
      box_lo_[d] = std::numeric_limits<float>::infinity();
      box_hi_[d] = -std::numeric_limits<float>::infinity();
    }
  }
  const auto base = static_cast<std::uint32_t>(points_.size());
  points_.insert(points_.end(), points.begin(), points.end());
  std::vector<std::uint32_t> grown;  // leaves that passed max_leaf
  const auto max_leaf = static_cast<std::size_t>(params_.max_leaf);
  for (std::size_t i = 0; i < points.size(); ++i) {
    const Point3f& p = points[i];
    for (int d = 0; d < 3; ++d) {
      box_lo_[d] = std::min(box_lo_[d], p[d]);
      box_hi_[d] = std::max(box_hi_[d], p[d]);
    }
    std::uint32_t node = 0;
    while (nodes_[node].dim != kLeaf) {
      Node& n = nodes_[node];
      ++n.count;
      node = p[static_cast<Eigen::Index>(n.dim)] < n.cut ? n.left : n.right;
    }
    Bucket& b = buckets_[nodes_[node].left];
    b.push(p, base + static_cast<std::uint32_t>(i));
    if (b.size() == max_leaf + 1) grown.push_back(node);
  }
  for (const std::uint32_t node : grown) split_leaf(node);
  rebalance(0);
}

std::uint32_t IncrementalIndex::count_of(std::uint32_t node) const {
  const Node& n = nodes_[node];
  return n.dim == kLeaf ? static_cast<std::uint32_t>(buckets_[n.left].size()) : n.count;
}

std::uint32_t IncrementalIndex::new_node(const Node& n) {
  if (!free_nodes_.empty()) {
    const std::uint32_t id = free_nodes_.back();
    free_nodes_.pop_back();
    nodes_[id] = n;
    return id;
  }
  nodes_.push_back(n);
  return static_cast<std::uint32_t>(nodes_.size() - 1);
}

std::uint32_t IncrementalIndex::new_bucket(Bucket&& b) {
  if (!free_buckets_.empty()) {
    const std::uint32_t id = free_buckets_.back();
    free_buckets_.pop_back();
    buckets_[id] = std::move(b);
    return id;
  }
  buckets_.push_back(std::move(b));
  return static_cast<std::uint32_t>(buckets_.size() - 1);
}

// Moves every point below `node` into `into` and frees the nodes and buckets
// below (not `node` itself).
void IncrementalIndex::gather(std::uint32_t node, Bucket& into) {
  const Node n = nodes_[node];
  if (n.dim == kLeaf) {
    Bucket& b = buckets_[n.left];
    into.x.insert(into.x.end(), b.x.begin(), b.x.end());
    into.y.insert(into.y.end(), b.y.begin(), b.y.end());
    into.z.insert(into.z.end(), b.z.begin(), b.z.end());
    into.idx.insert(into.idx.end(), b.idx.begin(), b.idx.end());
    b = Bucket{};
    free_buckets_.push_back(n.left);
    return;
  }
  gather(n.left, into);
  gather(n.right, into);
  free_nodes_.push_back(n.left);
  free_nodes_.push_back(n.right);
}

// Scapegoat rule: rebuild the highest subtree that is out of balance.
void IncrementalIndex::rebalance(std::uint32_t node) {
  const Node& n = nodes_[node];
  if (n.dim == kLeaf) return;
  const std::uint32_t total = n.count;
  const std::uint32_t heavy = std::max(count_of(n.left), count_of(n.right));
  if (total > 4U * static_cast<std::uint32_t>(params_.max_leaf) && 4ULL * heavy > 3ULL * total) {
    Bucket all;
    all.x.reserve(total);
    all.y.reserve(total);
    all.z.reserve(total);
    all.idx.reserve(total);
    gather(node, all);
    const std::uint32_t b = new_bucket(std::move(all));
    nodes_[node] = Node{0, kLeaf, b, 0, 0};
    split_leaf(node);
    return;
  }
  const std::uint32_t l = n.left, r = n.right;
  rebalance(l);
  rebalance(r);
}

// Replaces leaf `node` by a balanced subtree (median splits along the widest
// side of its points' box) until every leaf holds <= leaf_size points, or the
// remaining points are all equal.
void IncrementalIndex::split_leaf(std::uint32_t node) {
  const std::uint32_t bucket_id = nodes_[node].left;
  Bucket& b = buckets_[bucket_id];
  const std::size_t n = b.size();
  if (n <= static_cast<std::size_t>(params_.leaf_size)) return;
  float lo[3] = {std::numeric_limits<float>::infinity(), std::numeric_limits<float>::infinity(),
                 std::numeric_limits<float>::infinity()};
  float hi[3] = {-lo[0], -lo[1], -lo[2]};
  const float* coords[3] = {b.x.data(), b.y.data(), b.z.data()};
  for (int d = 0; d < 3; ++d)
    for (std::size_t i = 0; i < n; ++i) {
      lo[d] = std::min(lo[d], coords[d][i]);
      hi[d] = std::max(hi[d], coords[d][i]);
    }
  int dim = 0;
  for (int d = 1; d < 3; ++d)
    if (hi[d] - lo[d] > hi[dim] - lo[dim]) dim = d;
  if (!(hi[dim] > lo[dim])) return;  // all points equal: stays one leaf
  std::vector<float> vals(coords[dim], coords[dim] + n);
  std::nth_element(vals.begin(), vals.begin() + static_cast<std::ptrdiff_t>(n / 2), vals.end());
  float cut = vals[n / 2];
  if (!(cut > lo[dim])) cut = lo[dim] + 0.5F * (hi[dim] - lo[dim]);  // many equal low values
  if (!(cut > lo[dim])) cut = hi[dim];                               // adjacent floats
  Bucket left, right;
  for (std::size_t i = 0; i < n; ++i) {
    const Point3f p(b.x[i], b.y[i], b.z[i]);
    (p[dim] < cut ? left : right).push(p, b.idx[i]);
  }
  buckets_[bucket_id] = std::move(left);
  const std::uint32_t right_bucket = new_bucket(std::move(right));
  const std::uint32_t left_node = new_node(Node{0, kLeaf, bucket_id, 0, 0});
  const std::uint32_t right_node = new_node(Node{0, kLeaf, right_bucket, 0, 0});
  nodes_[node] = Node{cut, static_cast<std::uint32_t>(dim), left_node, right_node, static_cast<std::uint32_t>(n)};
  split_leaf(left_node);
  split_leaf(right_node);
}

void IncrementalIndex::check(const Point3f& q) const { detail::check_query("incremental", !nodes_.empty(), q); }

float IncrementalIndex::root_distance(const float* q, float* off) const {
  float rd = 0;
  for (int d = 0; d < 3; ++d) {
    off[d] = 0;
    if (q[d] < box_lo_[d]) off[d] = q[d] - box_lo_[d];
    if (q[d] > box_hi_[d]) off[d] = q[d] - box_hi_[d];
    rd += off[d] * off[d];
  }
  return rd;
}

// Arya & Mount's incremental distance with plane cuts (see kdtree.cpp).
void IncrementalIndex::search_nn(std::uint32_t node, float rd, float* off, const float* q, float& best,
                                 std::uint32_t& best_idx) const {
  for (;;) {
    const Node& n = nodes_[node];
    if (n.dim == kLeaf) {
      const Bucket& b = buckets_[n.left];
      const std::size_t cnt = b.size();
      const float* xs = b.x.data();
      const float* ys = b.y.data();
      const float* zs = b.z.data();
      std::size_t best_i = cnt;
      for (std::size_t i = 0; i < cnt; ++i) {
        const float d = squared_distance(q[0], q[1], q[2], xs[i], ys[i], zs[i]);
        if (d <= best) {
          best = d;
          best_i = i;
        }
      }
      if (best_i != cnt) best_idx = b.idx[best_i];
      return;
    }
    const float diff = q[n.dim] - n.cut;
    const std::uint32_t near_child = diff < 0 ? n.left : n.right;
    const std::uint32_t far_child = diff < 0 ? n.right : n.left;
    const float old = off[n.dim];
    const float far_rd = rd - old * old + diff * diff;
    if (far_rd <= best) {
      search_nn(near_child, rd, off, q, best, best_idx);
      if (far_rd <= best) {
        off[n.dim] = diff;
        search_nn(far_child, far_rd, off, q, best, best_idx);
        off[n.dim] = old;
      }
      return;
    }
    node = near_child;
  }
}

template <typename Collect>
void IncrementalIndex::search_collect(std::uint32_t node, float rd, float* off, const float* q, Collect& c) const {
  const Node& n = nodes_[node];
  if (n.dim == kLeaf) {
    const Bucket& b = buckets_[n.left];
    for (std::size_t i = 0; i < b.size(); ++i) {
      const float d = squared_distance(q[0], q[1], q[2], b.x[i], b.y[i], b.z[i]);
      if (d <= c.bound()) c.add(d, b.idx[i]);
    }
    return;
  }
  const float diff = q[n.dim] - n.cut;
  search_collect(diff < 0 ? n.left : n.right, rd, off, q, c);
  const float old = off[n.dim];
  const float far_rd = rd - old * old + diff * diff;
  if (far_rd <= c.bound()) {
    off[n.dim] = diff;
    search_collect(diff < 0 ? n.right : n.left, far_rd, off, q, c);
    off[n.dim] = old;
  }
}

Neighbor IncrementalIndex::nearest_bounded(const float* q, float bound_sq, std::uint32_t seed) const {
  float off[3];
  const float rd = root_distance(q, off);
  float best = bound_sq;
  std::uint32_t best_idx = seed;
  if (rd <= best) search_nn(0, rd, off, q, best, best_idx);
  if (best_idx == Neighbor::kNone) return Neighbor{};
  return Neighbor{best_idx, best};
}

Neighbor IncrementalIndex::nearest(const Point3f& query, float max_dist) const {
  check(query);
  detail::check_distance("incremental", "max_dist", max_dist);
  const float q[3] = {query.x(), query.y(), query.z()};
  return nearest_bounded(q, squared_limit(max_dist), Neighbor::kNone);
}

void IncrementalIndex::knn(const Point3f& query, std::size_t k, float max_dist, std::vector<Neighbor>& out) const {
  check(query);
  detail::check_distance("incremental", "max_dist", max_dist);
  out.clear();
  if (k == 0) return;
  const float q[3] = {query.x(), query.y(), query.z()};
  float off[3];
  const float rd = root_distance(q, off);
  const float limit = squared_limit(max_dist);
  if (k >= points_.size()) {
    detail::AllCollector c{limit, out};
    if (rd <= limit) search_collect(0, rd, off, q, c);
    detail::sort_by_distance(out);
  } else {
    out.reserve(k);
    detail::KnnCollector c{k, limit, out};
    if (rd <= limit) search_collect(0, rd, off, q, c);
  }
}

void IncrementalIndex::radius(const Point3f& query, float r, std::size_t max_results,
                              std::vector<Neighbor>& out) const {
  check(query);
  detail::check_distance("incremental", "radius", r);
  knn(query, max_results == 0 ? points_.size() : max_results, r, out);
}

void IncrementalIndex::nearest_batch(std::span<const Point3f> queries, float max_dist, std::span<Neighbor> out,
                                     int threads) const {
  detail::check_batch(queries.size(), out.size(), threads);
  detail::check_distance("incremental", "max_dist", max_dist);
  if (nodes_.empty()) throw std::logic_error("incremental: query before build()");
  for (const Point3f& q : queries)
    if (!q.allFinite()) throw InvalidArgument("incremental: query point has a non-finite coordinate");
  const float limit = squared_limit(max_dist);
  const std::size_t n = queries.size();
  auto run_block = [&](std::size_t block) {
    const std::size_t begin = block * kBatchBlock;
    const std::size_t end = std::min(n, begin + kBatchBlock);
    std::uint32_t prev = Neighbor::kNone;
    for (std::size_t i = begin; i < end; ++i) {
      const float q[3] = {queries[i].x(), queries[i].y(), queries[i].z()};
      float bound = limit;
      std::uint32_t seed = Neighbor::kNone;
      if (params_.chain_hints && prev != Neighbor::kNone) {
        const float d = squared_distance(queries[i], points_[prev]);
        if (d <= bound) {
          bound = d;
          seed = prev;
        }
      }
      out[i] = nearest_bounded(q, bound, seed);
      if (out[i].found()) prev = out[i].index;
    }
  };
  const std::size_t blocks = (n + kBatchBlock - 1) / kBatchBlock;
  if (threads == 1 || blocks <= 1) {
    for (std::size_t b = 0; b < blocks; ++b) run_block(b);
    return;
  }
  tbb::task_arena arena(threads);
  arena.execute([&] {
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, blocks, 1), [&](const tbb::blocked_range<std::size_t>& r) {
      for (std::size_t b = r.begin(); b != r.end(); ++b) run_block(b);
    });
  });
}

std::size_t IncrementalIndex::leaf_count() const {
  if (nodes_.empty()) return 0;
  std::size_t c = 0;
  std::vector<std::uint32_t> stack{0};
  while (!stack.empty()) {
    const Node& n = nodes_[stack.back()];
    stack.pop_back();
    if (n.dim == kLeaf) {
      ++c;
    } else {
      stack.push_back(n.left);
      stack.push_back(n.right);
    }
  }
  return c;
}

std::size_t IncrementalIndex::depth() const {
  if (nodes_.empty()) return 0;
  std::size_t best = 0;
  std::vector<std::pair<std::uint32_t, std::size_t>> stack{{0, 1}};
  while (!stack.empty()) {
    auto [node, d] = stack.back();
    stack.pop_back();
    best = std::max(best, d);
    if (nodes_[node].dim != kLeaf) {
      stack.emplace_back(nodes_[node].left, d + 1);
      stack.emplace_back(nodes_[node].right, d + 1);
    }
  }
  return best;
}

}  // namespace rescuemap
