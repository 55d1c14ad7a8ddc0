#include "rescuemap/search/kdtree.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <string>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/partitioner.h>
#include <tbb/task_arena.h>

#include "rescuemap/core/error.hpp"
#include "rescuemap/search/detail/checks.hpp"
#include "rescuemap/search/detail/collectors.hpp"
#include "rescuemap/search/detail/morton.hpp"
#include "rescuemap/search/distance.hpp"

// Measured on 3dtk_dat (scan001 moved by its pose against scan000, 81k x 81k,
// 100 mm, 1 thread; bench-nns, see docs/benchmarks.md for the numbers):
//  * SoA leaves in leaf order instead of an index array into the caller's
//    points (nanoflann's layout): the biggest single gain.
//  * The gap bounds [left max, right min] instead of one cut value: fewer cells
//    entered at 100 mm.
//  * Bound from max_dist at the root and the distance to the root box: queries
//    far from the model (scan001 sees parts scan000 does not) end at the root.
//  * chain_hints (bound from the previous query's answer): kept, see the bench.
//  * sort_queries (Morton order): scans are already ordered along scan lines;
//    off by default, see the bench.

namespace rescuemap {

namespace {
constexpr std::uint32_t kLeafDim = 3;
constexpr std::size_t kBatchBlock = 256;  // fixed: results never depend on the thread count

}  // namespace

void KdTreeParams::validate() const { require_in_range("kdtree.leaf_size", leaf_size, 1, 256); }

KdTree::KdTree(KdTreeParams params) : params_(params) { params_.validate(); }

void KdTree::build(std::span<const Point3f> points) {
  detail::check_build_input("kdtree", points);
  const auto n = static_cast<std::uint32_t>(points.size());
  std::vector<Item> items(n);
  for (std::uint32_t i = 0; i < n; ++i) items[i] = Item{{points[i].x(), points[i].y(), points[i].z()}, i};
  for (int d = 0; d < 3; ++d) {
    box_lo_[d] = std::numeric_limits<float>::infinity();
    box_hi_[d] = -std::numeric_limits<float>::infinity();
  }
  for (const Item& it : items)
    for (int d = 0; d < 3; ++d) {
      box_lo_[d] = std::min(box_lo_[d], it.p[d]);
      box_hi_[d] = std::max(box_hi_[d], it.p[d]);
    }
  nodes_.clear();
  nodes_.reserve(2 * (n / static_cast<std::uint32_t>(params_.leaf_size) + 1));
  float lo[3] = {box_lo_[0], box_lo_[1], box_lo_[2]};
  float hi[3] = {box_hi_[0], box_hi_[1], box_hi_[2]};
  build_node(items, 0, n, lo, hi);
  xs_.resize(n);
  ys_.resize(n);
  zs_.resize(n);
  index_.resize(n);
  slot_of_.resize(n);
  for (std::uint32_t s = 0; s < n; ++s) {
    xs_[s] = items[s].p[0];
    ys_[s] = items[s].p[1];
    zs_[s] = items[s].p[2];
    index_[s] = items[s].idx;
    slot_of_[items[s].idx] = s;
  }
  built_ = true;
}

// Median split along the widest side of the node's cell (the root box narrowed
// by the gaps above it: no extra pass over the points per level). When the
// median does not separate (many equal coordinates) the cell is tightened to
// the points' real box once and the axis chosen again.
std::uint32_t KdTree::build_node(std::vector<Item>& items, std::uint32_t begin, std::uint32_t end, float* lo,
                                 float* hi) {
  const auto id = static_cast<std::uint32_t>(nodes_.size());
  nodes_.push_back(Node{0, 0, 0, 0});
  const std::uint32_t count = end - begin;
  auto make_leaf = [&] { nodes_[id] = Node{0, 0, begin, kLeafDim | (count << 2)}; };
  if (count <= static_cast<std::uint32_t>(params_.leaf_size)) {
    make_leaf();
    return id;
  }
  auto widest = [&] {
    int d = 0;
    for (int e = 1; e < 3; ++e)
      if (hi[e] - lo[e] > hi[d] - lo[d]) d = e;
    return d;
  };
  const std::uint32_t mid = begin + count / 2;
  int dim = widest();
  float lo_max = 0;
  float hi_min = 0;
  for (int attempt = 0; attempt < 2; ++attempt) {
    if (!(hi[dim] > lo[dim])) {
      if (attempt == 1) break;
    } else {
      std::nth_element(items.begin() + begin, items.begin() + mid, items.begin() + end,
                       [dim](const Item& a, const Item& b) { return a.p[dim] < b.p[dim]; });
      lo_max = -std::numeric_limits<float>::infinity();
      for (std::uint32_t i = begin; i < mid; ++i) lo_max = std::max(lo_max, items[i].p[dim]);
      hi_min = items[mid].p[dim];
      if (lo_max < hi_min || attempt == 1) break;
    }
    // Tighten the cell to the points and choose again.
    for (int d = 0; d < 3; ++d) {
      lo[d] = std::numeric_limits<float>::infinity();
      hi[d] = -std::numeric_limits<float>::infinity();
    }
    for (std::uint32_t i = begin; i < end; ++i)
      for (int d = 0; d < 3; ++d) {
        lo[d] = std::min(lo[d], items[i].p[d]);
        hi[d] = std::max(hi[d], items[i].p[d]);
      }
    dim = widest();
    if (!(hi[dim] > lo[dim])) break;  // all points equal: one (large) leaf
  }
  if (!(hi[dim] > lo[dim])) {
    make_leaf();
    return id;
  }
  float child_lo[3] = {lo[0], lo[1], lo[2]};
  float child_hi[3] = {hi[0], hi[1], hi[2]};
  child_hi[dim] = lo_max;
  build_node(items, begin, mid, child_lo, child_hi);
  for (int d = 0; d < 3; ++d) {
    child_lo[d] = lo[d];
    child_hi[d] = hi[d];
  }
  child_lo[dim] = hi_min;
  const std::uint32_t right = build_node(items, mid, end, child_lo, child_hi);
  nodes_[id] = Node{lo_max, hi_min, right, static_cast<std::uint32_t>(dim)};
  return id;
}

Point3f KdTree::point(std::uint32_t i) const {
  const std::uint32_t s = slot_of_.at(i);
  return Point3f(xs_[s], ys_[s], zs_[s]);
}

void KdTree::check(const Point3f& q) const { detail::check_query("kdtree", built_, q); }

// Squared distance from q to the root box, per-axis offsets in off[].
float KdTree::root_distance(const float* q, float* off) const {
  float rd = 0;
  for (int d = 0; d < 3; ++d) {
    off[d] = 0;
    if (q[d] < box_lo_[d]) off[d] = q[d] - box_lo_[d];
    if (q[d] > box_hi_[d]) off[d] = q[d] - box_hi_[d];
    rd += off[d] * off[d];
  }
  return rd;
}

// Arya & Mount's incremental distance: rd is a lower bound on the squared
// distance from q to any point below `node`, off[d] the offset that makes up
// the d-th term. Entering the far child replaces one term only.
void KdTree::search_nn(std::uint32_t node, float rd, float* off, const float* q, float& best,
                       std::uint32_t& best_slot) const {
  for (;;) {
    const Node& n = nodes_[node];
    const std::uint32_t dim = n.meta & 3U;
    if (dim == kLeafDim) {
      const std::uint32_t b = n.link;
      const std::uint32_t e = b + (n.meta >> 2);
      const float qx = q[0], qy = q[1], qz = q[2];
      for (std::uint32_t i = b; i < e; ++i) {
        const float d = squared_distance(qx, qy, qz, xs_[i], ys_[i], zs_[i]);
        if (d <= best) {
          best = d;
          best_slot = i;
        }
      }
      return;
    }
    const float v = q[dim];
    const float diff_lo = v - n.lo_max;
    const float diff_hi = v - n.hi_min;
    std::uint32_t near_child, far_child;
    float cut;
    if (diff_lo + diff_hi < 0) {
      near_child = node + 1;
      far_child = n.link;
      cut = diff_hi;
    } else {
      near_child = n.link;
      far_child = node + 1;
      cut = diff_lo;
    }
    const float old = off[dim];
    const float far_rd = rd - old * old + cut * cut;
    if (far_rd <= best) {
      search_nn(near_child, rd, off, q, best, best_slot);
      if (far_rd <= best) {  // best may have shrunk
        off[dim] = cut;
        search_nn(far_child, far_rd, off, q, best, best_slot);
        off[dim] = old;
      }
      return;
    }
    node = near_child;  // far side pruned: iterate instead of recursing
  }
}

template <typename Collect>
void KdTree::search_collect(std::uint32_t node, float rd, float* off, const float* q, Collect& c) const {
  const Node& n = nodes_[node];
  const std::uint32_t dim = n.meta & 3U;
  if (dim == kLeafDim) {
    const std::uint32_t b = n.link;
    const std::uint32_t e = b + (n.meta >> 2);
    for (std::uint32_t i = b; i < e; ++i) {
      const float d = squared_distance(q[0], q[1], q[2], xs_[i], ys_[i], zs_[i]);
      if (d <= c.bound()) c.add(d, i);
    }
    return;
  }
  const float v = q[dim];
  const float diff_lo = v - n.lo_max;
  const float diff_hi = v - n.hi_min;
  const bool left_first = diff_lo + diff_hi < 0;
  const std::uint32_t near_child = left_first ? node + 1 : n.link;
  const std::uint32_t far_child = left_first ? n.link : node + 1;
  const float cut = left_first ? diff_hi : diff_lo;
  search_collect(near_child, rd, off, q, c);
  const float old = off[dim];
  const float far_rd = rd - old * old + cut * cut;
  if (far_rd <= c.bound()) {
    off[dim] = cut;
    search_collect(far_child, far_rd, off, q, c);
    off[dim] = old;
  }
}

Neighbor KdTree::nearest_bounded(const Point3f& query, float bound_sq, std::uint32_t seed) const {
  const float q[3] = {query.x(), query.y(), query.z()};
  float off[3];
  const float rd = root_distance(q, off);
  float best = bound_sq;
  std::uint32_t best_slot = seed == Neighbor::kNone ? Neighbor::kNone : slot_of_[seed];
  if (rd <= best) search_nn(0, rd, off, q, best, best_slot);
  if (best_slot == Neighbor::kNone) return Neighbor{};
  return Neighbor{index_[best_slot], best};
}

Neighbor KdTree::nearest(const Point3f& query, float max_dist) const {
  check(query);
  detail::check_distance("kdtree", "max_dist", max_dist);
  return nearest_bounded(query, squared_limit(max_dist), Neighbor::kNone);
}

void KdTree::knn(const Point3f& query, std::size_t k, float max_dist, std::vector<Neighbor>& out) const {
  check(query);
  detail::check_distance("kdtree", "max_dist", max_dist);
  out.clear();
  if (k == 0) return;
  const float q[3] = {query.x(), query.y(), query.z()};
  float off[3];
  const float rd = root_distance(q, off);
  const float limit = squared_limit(max_dist);
  if (k >= index_.size()) {
    detail::AllCollector c{limit, out};
    if (rd <= limit) search_collect(0, rd, off, q, c);
    detail::sort_by_distance(out);
  } else {
    out.reserve(k);
    detail::KnnCollector c{k, limit, out};
    if (rd <= limit) search_collect(0, rd, off, q, c);
  }
  for (Neighbor& nb : out) nb.index = index_[nb.index];
}

void KdTree::radius(const Point3f& query, float r, std::size_t max_results, std::vector<Neighbor>& out) const {
  check(query);
  detail::check_distance("kdtree", "radius", r);
  knn(query, max_results == 0 ? index_.size() : max_results, r, out);
}

void KdTree::run_batch(std::span<const Point3f> queries, const std::uint32_t* hints, float max_dist,
                       std::span<Neighbor> out, int threads) const {
  detail::check_batch(queries.size(), out.size(), threads);
  detail::check_distance("kdtree", "max_dist", max_dist);
  if (!built_) throw std::logic_error("kdtree: query before build()");
  for (const Point3f& q : queries)
    if (!q.allFinite()) throw InvalidArgument("kdtree: query point has a non-finite coordinate");
  const float limit = squared_limit(max_dist);
  std::vector<std::uint32_t> order;
  if (params_.sort_queries) order = detail::morton_order(queries);
  const std::size_t n = queries.size();
  auto run_block = [&](std::size_t block) {
    const std::size_t begin = block * kBatchBlock;
    const std::size_t end = std::min(n, begin + kBatchBlock);
    std::uint32_t prev = Neighbor::kNone;  // previous answer in this block (original index)
    for (std::size_t j = begin; j < end; ++j) {
      const std::size_t i = order.empty() ? j : order[j];
      const Point3f& q = queries[i];
      float bound = limit;
      std::uint32_t seed = Neighbor::kNone;
      auto offer = [&](std::uint32_t cand) {
        if (cand == Neighbor::kNone || cand >= index_.size()) return;
        const std::uint32_t s = slot_of_[cand];
        const float d = squared_distance(q.x(), q.y(), q.z(), xs_[s], ys_[s], zs_[s]);
        if (d <= bound) {
          bound = d;
          seed = cand;
        }
      };
      if (hints != nullptr) offer(hints[i]);
      if (params_.chain_hints) offer(prev);
      const Neighbor nb = nearest_bounded(q, bound, seed);
      out[i] = nb;
      if (nb.found()) prev = nb.index;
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

void KdTree::nearest_batch(std::span<const Point3f> queries, float max_dist, std::span<Neighbor> out,
                           int threads) const {
  run_batch(queries, nullptr, max_dist, out, threads);
}

void KdTree::nearest_batch_hinted(std::span<const Point3f> queries, std::span<const std::uint32_t> hints,
                                  float max_dist, std::span<Neighbor> out, int threads) const {
  if (hints.size() != queries.size())
    throw InvalidArgument("kdtree: hints size " + std::to_string(hints.size()) + " != " +
                          std::to_string(queries.size()) + " queries");
  run_batch(queries, hints.data(), max_dist, out, threads);
}

}  // namespace rescuemap
