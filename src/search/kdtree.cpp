#include "rescuemap/search/kdtree.hpp"

#include <algorithm>
#include <bit>
#include <cmath>
#if defined(__AVX512F__)
#include <immintrin.h>
#endif
#include <limits>
#include <numeric>
#include <string>

#include "rescuemap/core/error.hpp"
#include "rescuemap/core/parallel.hpp"
#include "rescuemap/search/detail/checks.hpp"
#include "rescuemap/search/detail/collectors.hpp"
#include "rescuemap/search/detail/morton.hpp"
#include "rescuemap/search/distance.hpp"

namespace rescuemap {

namespace {
constexpr std::uint32_t kLeafDim = 3;
constexpr std::size_t kQueryBlock = 256;  // fixed: results never depend on the thread count
constexpr std::uint32_t kLeafLane = KdTree::kChunk;  // leaf slots come in chunks of 16 floats (one AVX-512 register)
constexpr std::uint32_t padded(std::uint32_t count) { return (count + kLeafLane - 1) / kLeafLane * kLeafLane; }
static_assert(KdTree::kChunk == kLeafLane);
constexpr std::uint32_t kSampleSplitAbove = 4096;  // nodes larger than this split at a sample median
constexpr std::uint32_t kSample = 63;

#if defined(__AVX512F__)
// Squared distances from q (broadcast per axis) to the 16 points of one leaf chunk
// (SoA: 16 x, 16 y, 16 z), with the fma sequence of squared_distance() (same floats).
inline __m512 kdtree_chunk_sq_dist(__m512 qx, __m512 qy, __m512 qz, const float* chunk) {
  const __m512 dx = _mm512_sub_ps(qx, _mm512_loadu_ps(chunk));
  const __m512 dy = _mm512_sub_ps(qy, _mm512_loadu_ps(chunk + kLeafLane));
  const __m512 dz = _mm512_sub_ps(qz, _mm512_loadu_ps(chunk + 2 * kLeafLane));
  return _mm512_fmadd_ps(dz, dz, _mm512_fmadd_ps(dy, dy, _mm512_mul_ps(dx, dx)));
}
#endif

}  // namespace

void KdTreeParams::validate() const {
  require_in_range("kdtree.leaf_size", leaf_size, 1, 256);
  require_in_range("kdtree.median_below_leaves", median_below_leaves, 0, 1 << 24);
}

KdTree::KdTree(KdTreeParams params) : params_(params) { params_.validate(); }

void KdTree::build(std::span<const Point3f> points) {
  detail::check_build_input("kdtree", points);
  built_ = false;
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
  cells_.clear();
  dup_indices_.clear();
  const std::size_t node_guess = 2 * (n / static_cast<std::uint32_t>(params_.leaf_size) + 1);
  nodes_.reserve(node_guess);
  if (params_.start_at_hint_leaf) cells_.reserve(node_guess);
  float lo[3] = {box_lo_[0], box_lo_[1], box_lo_[2]};
  float hi[3] = {box_hi_[0], box_hi_[1], box_hi_[2]};
  build_node(items, 0, n, lo, hi, Neighbor::kNone);
  // Leaves were created left to right, so item order is leaf order. Each leaf
  // gets a multiple of kLeafLane slots (padding at +inf: never closer than a real
  // point) so the 1-NN leaf scan is whole vector chunks without a remainder.
  std::size_t slots = 0;
  for (const Node& nd : nodes_)
    if ((nd.meta & 3U) == kLeafDim) slots += padded(nd.meta >> 2);
  constexpr float kPadding = std::numeric_limits<float>::infinity();  // padding slots never win a distance test
  pts_.assign(3 * slots, kPadding);
  index_.assign(slots + dup_indices_.size(), Neighbor::kNone);
  leaf_of_.assign(params_.start_at_hint_leaf ? slots : 0, 0);
  slot_of_.resize(n);
  std::uint32_t next = 0;
  for (std::uint32_t id = 0; id < nodes_.size(); ++id) {
    Node& nd = nodes_[id];
    if ((nd.meta & 3U) != kLeafDim) continue;
    const std::uint32_t count = nd.meta >> 2;
    const std::uint32_t first_item = nd.link;
    for (std::uint32_t k = 0; k < count; ++k) {
      const Item& it = items[first_item + k];
      const std::uint32_t s = next + k;
      float* chunk = &pts_[3 * (s & ~(kLeafLane - 1))];
      chunk[s % kLeafLane] = it.p[0];
      chunk[kLeafLane + s % kLeafLane] = it.p[1];
      chunk[2 * kLeafLane + s % kLeafLane] = it.p[2];
      index_[s] = it.idx;
      slot_of_[it.idx] = s;
      if (!leaf_of_.empty()) leaf_of_[s] = id;
    }
    // Duplicates of a collapsed leaf: found through the representative's slot,
    // reported under their own index from a virtual slot past the real ones.
    const std::uint32_t dups = std::bit_cast<std::uint32_t>(nd.hi_min);
    if (dups > 0) {
      const std::uint32_t first_dup = std::bit_cast<std::uint32_t>(nd.lo_max);
      const auto virtual_base = static_cast<std::uint32_t>(slots) + first_dup;
      for (std::uint32_t j = 0; j < dups; ++j) {
        const std::uint32_t idx = dup_indices_[first_dup + j];
        index_[virtual_base + j] = idx;
        slot_of_[idx] = next;
      }
      nd.lo_max = std::bit_cast<float>(virtual_base);
    }
    nd.link = next;
    next += padded(count);
  }
  built_ = true;
}

// Split along the widest side of the node's *tight* point box (one pass per
// level, as nanoflann). Nodes of more than median_below_leaves leaves' worth of
// points split at the box's midpoint: with a tight box this is the sliding
// midpoint of Maneewongvatana & Mount ("It's okay to be skinny, if your friends
// are fat", 1999; nanoflann's rule too): cuts fall into empty space between
// clusters, scan lines and walls, so the gaps are wide and balls prune. Smaller
// nodes split at the median rounded to whole leaves (the left side gets
// floor(L/2) full leaves of leaf_size points, so nearly every leaf is full and
// padding stays small). Measured: splitting along the widest side of the cell
// narrowed by the gaps above (the first version) cut walls across their
// thickness, so queries near a wall visited both halves; the tight box never
// splits a flat surface across its thin side. When the median does not
// separate (equal coordinates), the box midpoint does (a partition).
std::uint32_t KdTree::build_node(std::vector<Item>& items, std::uint32_t begin, std::uint32_t end, float* lo,
                                 float* hi, std::uint32_t parent) {
  const auto id = static_cast<std::uint32_t>(nodes_.size());
  nodes_.push_back(Node{0, 0, 0, 0});
  const std::uint32_t count = end - begin;
  // lo/hi come in as the partition cell (root box narrowed by the ancestors'
  // gaps: what the climb tests, larger than the tight box, so it climbs less)
  // and are replaced by the tight box for the split.
  if (params_.start_at_hint_leaf) cells_.push_back(Cell{{lo[0], lo[1], lo[2]}, {hi[0], hi[1], hi[2]}, parent});
  const float cell_lo[3] = {lo[0], lo[1], lo[2]};
  const float cell_hi[3] = {hi[0], hi[1], hi[2]};
  {
    // Locals, not lo/hi: stores through pointers that may alias the items
    // kept this loop in memory (a third of the build time, perf annotate).
    float l0 = items[begin].p[0], l1 = items[begin].p[1], l2 = items[begin].p[2];
    float h0 = l0, h1 = l1, h2 = l2;
    for (std::uint32_t i = begin + 1; i < end; ++i) {
      const Item& it = items[i];
      l0 = std::min(l0, it.p[0]);
      l1 = std::min(l1, it.p[1]);
      l2 = std::min(l2, it.p[2]);
      h0 = std::max(h0, it.p[0]);
      h1 = std::max(h1, it.p[1]);
      h2 = std::max(h2, it.p[2]);
    }
    lo[0] = l0, lo[1] = l1, lo[2] = l2;
    hi[0] = h0, hi[1] = h1, hi[2] = h2;
  }
  const auto leaf = static_cast<std::uint32_t>(params_.leaf_size);
  int dim = 0;
  for (int e = 1; e < 3; ++e)
    if (hi[e] - lo[e] > hi[dim] - lo[dim]) dim = e;
  if (count <= leaf) {
    nodes_[id] = Node{0, 0, begin, kLeafDim | (count << 2)};
    return id;
  }
  if (!(hi[dim] > lo[dim])) {
    // More than leaf_size identical points cannot be split: keep one as the
    // leaf's only point (1-NN scans one chunk, ties may return either index)
    // and list the others, which k-NN / radius report at the same distance.
    const auto first_dup = static_cast<std::uint32_t>(dup_indices_.size());
    for (std::uint32_t i = begin + 1; i < end; ++i) dup_indices_.push_back(items[i].idx);
    nodes_[id] = Node{std::bit_cast<float>(first_dup), std::bit_cast<float>(count - 1), begin, kLeafDim | (1U << 2)};
    return id;
  }
  const std::uint32_t leaves = (count + leaf - 1) / leaf;
  std::uint32_t mid = begin + (leaves / 2) * leaf;
  float lo_max = -std::numeric_limits<float>::infinity();
  float hi_min = std::numeric_limits<float>::infinity();
  bool split = false;
  // Large nodes: the sliding midpoint (below); nodes of at most
  // median_below_leaves leaves' worth of points: the leaf-rounded median.
  const bool midpoint = count > static_cast<std::uint64_t>(params_.median_below_leaves) * leaf;
  if (!midpoint && count > kSampleSplitAbove) {
    // Large nodes: the median of a strided sample as the cut, then one
    // partition pass (nth_element over all points costs ~3 passes). Only the
    // small subtrees below get exact, leaf-rounded medians, so at most one
    // partial leaf per such subtree.
    float sample[kSample];
    const std::uint32_t stride = count / kSample;
    for (std::uint32_t k = 0; k < kSample; ++k) sample[k] = items[begin + k * stride].p[dim];
    std::nth_element(sample, sample + kSample / 2, sample + kSample);
    const float cut = sample[kSample / 2];
    const auto it = std::partition(items.begin() + begin, items.begin() + end,
                                   [dim, cut](const Item& x) { return x.p[dim] < cut; });
    mid = static_cast<std::uint32_t>(it - items.begin());
    if (mid - begin >= count / 8 && end - mid >= count / 8) {
      for (std::uint32_t i = begin; i < mid; ++i) lo_max = std::max(lo_max, items[i].p[dim]);
      for (std::uint32_t i = mid; i < end; ++i) hi_min = std::min(hi_min, items[i].p[dim]);
      split = true;
    } else {
      mid = begin + (leaves / 2) * leaf;  // a skewed sample: fall back to the exact median
    }
  }
  if (!split && !midpoint) {
    std::nth_element(items.begin() + begin, items.begin() + mid, items.begin() + end,
                     [dim](const Item& x, const Item& y) { return x.p[dim] < y.p[dim]; });
    lo_max = -std::numeric_limits<float>::infinity();
    for (std::uint32_t i = begin; i < mid; ++i) lo_max = std::max(lo_max, items[i].p[dim]);
    hi_min = items[mid].p[dim];
  }
  if (midpoint || !(lo_max < hi_min)) {
    // The tight box's midpoint (halves first: no overflow at huge coordinates).
    // lo < hi here, so the point at lo goes left and the one at hi right.
    float cut = 0.5F * lo[dim] + 0.5F * hi[dim];
    if (!(cut > lo[dim])) cut = hi[dim];
    const auto it = std::partition(items.begin() + begin, items.begin() + end,
                                   [dim, cut](const Item& x) { return x.p[dim] < cut; });
    mid = static_cast<std::uint32_t>(it - items.begin());
    lo_max = -std::numeric_limits<float>::infinity();
    hi_min = std::numeric_limits<float>::infinity();
    for (std::uint32_t i = begin; i < mid; ++i) lo_max = std::max(lo_max, items[i].p[dim]);
    for (std::uint32_t i = mid; i < end; ++i) hi_min = std::min(hi_min, items[i].p[dim]);
  }
  float child_lo[3] = {cell_lo[0], cell_lo[1], cell_lo[2]};
  float child_hi[3] = {cell_hi[0], cell_hi[1], cell_hi[2]};
  child_hi[dim] = lo_max;
  build_node(items, begin, mid, child_lo, child_hi, id);
  for (int d = 0; d < 3; ++d) {
    child_lo[d] = cell_lo[d];
    child_hi[d] = cell_hi[d];
  }
  child_lo[dim] = hi_min;
  const std::uint32_t right = build_node(items, mid, end, child_lo, child_hi, id);
  nodes_[id] = Node{lo_max, hi_min, right, static_cast<std::uint32_t>(dim)};
  return id;
}

KdTreeStats KdTree::stats() const {
  KdTreeStats st;
  for (const Node& nd : nodes_) {
    if ((nd.meta & 3U) != kLeafDim) continue;
    ++st.leaves;
    st.max_leaf_points = std::max<std::size_t>(st.max_leaf_points, nd.meta >> 2);
  }
  st.collapsed = dup_indices_.size();
  return st;
}

Point3f KdTree::point(std::uint32_t i) const {
  const std::uint32_t s = slot_of_.at(i);
  return Point3f(px(s), py(s), pz(s));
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

// Whole chunks of kLeafLane slots: the distances are one vector op per chunk
// (the same fma sequence as squared_distance(), so the same floats); a chunk with
// no distance <= best is skipped after one vector compare; otherwise its minimum
// (padding is +inf and never wins over a real point) becomes the bound and its
// lowest lane at that minimum the answer (the last such chunk on ties). With
// AVX-512 a chunk is one register and the tests are mask compares; the portable
// code computes the same with a tree of halvings for the minimum (a left fold of
// std::min is a 15-deep dependent chain; perf showed it as most of the scan).
void KdTree::scan_leaf(const Node& n, const float* q, float& best, std::uint32_t& best_slot) const {
  static_assert(kLeafLane == 16);
  const std::uint32_t b = n.link;
  const std::uint32_t e = b + padded(n.meta >> 2);
#if defined(__AVX512F__)
  const __m512 vx = _mm512_set1_ps(q[0]);
  const __m512 vy = _mm512_set1_ps(q[1]);
  const __m512 vz = _mm512_set1_ps(q[2]);
  for (std::uint32_t c = b; c < e; c += kLeafLane) {
    const __m512 d = kdtree_chunk_sq_dist(vx, vy, vz, &pts_[3 * c]);
    if (_mm512_cmp_ps_mask(d, _mm512_set1_ps(best), _CMP_LE_OQ) == 0) continue;
    const float m = _mm512_reduce_min_ps(d);
    const auto at_min = static_cast<std::uint32_t>(_mm512_cmp_ps_mask(d, _mm512_set1_ps(m), _CMP_EQ_OQ));
    best = m;
    best_slot = c + static_cast<std::uint32_t>(std::countr_zero(at_min));
  }
#else
  const float qx = q[0], qy = q[1], qz = q[2];
  for (std::uint32_t c = b; c < e; c += kLeafLane) {
    const float* chunk = &pts_[3 * c];
    float d[kLeafLane];
    for (std::uint32_t k = 0; k < kLeafLane; ++k)
      d[k] = squared_distance(qx, qy, qz, chunk[k], chunk[kLeafLane + k], chunk[2 * kLeafLane + k]);
    float h[8];
    for (std::uint32_t k = 0; k < 8; ++k) h[k] = std::min(d[k], d[k + 8]);
    for (std::uint32_t k = 0; k < 4; ++k) h[k] = std::min(h[k], h[k + 4]);
    const float m = std::min(std::min(h[0], h[2]), std::min(h[1], h[3]));
    if (m <= best) {
      std::uint32_t at_min = 0;
      for (std::uint32_t k = 0; k < kLeafLane; ++k) at_min |= static_cast<std::uint32_t>(d[k] == m) << k;
      best = m;
      best_slot = c + static_cast<std::uint32_t>(std::countr_zero(at_min));
    }
  }
#endif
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
      scan_leaf(n, q, best, best_slot);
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
  for (;;) {
    const Node& n = nodes_[node];
    const std::uint32_t dim = n.meta & 3U;
    if (dim == kLeafDim) {
      // Distances per chunk in vector code, then the (rarely taken) adds over
      // the real points only: padding must never be collected, even at +inf.
      const std::uint32_t b = n.link;
      const std::uint32_t e = b + (n.meta >> 2);
      for (std::uint32_t ch = b; ch < e; ch += kLeafLane) {
        const float* chunk = &pts_[3 * ch];
        const std::uint32_t cnt = std::min(kLeafLane, e - ch);
#if defined(__AVX512F__)
        // One mask compare against the bound; the adds visit only its set lanes,
        // in lane order (as the portable loop), re-testing the bound a k-NN add shrinks.
        const __m512 dv =
            kdtree_chunk_sq_dist(_mm512_set1_ps(q[0]), _mm512_set1_ps(q[1]), _mm512_set1_ps(q[2]), chunk);
        auto lanes = static_cast<std::uint32_t>(_mm512_cmp_ps_mask(dv, _mm512_set1_ps(c.bound()), _CMP_LE_OQ)) &
                     ((1U << cnt) - 1U);  // cnt <= 16: real points only, never padding
        if (lanes == 0) continue;
        alignas(64) float d[kLeafLane];
        _mm512_store_ps(d, dv);
        for (; lanes != 0; lanes &= lanes - 1) {
          const auto k = static_cast<std::uint32_t>(std::countr_zero(lanes));
          if (d[k] <= c.bound()) c.add(d[k], ch + k);
        }
#else
        float d[kLeafLane];
        for (std::uint32_t k = 0; k < kLeafLane; ++k)
          d[k] = squared_distance(q[0], q[1], q[2], chunk[k], chunk[kLeafLane + k], chunk[2 * kLeafLane + k]);
        for (std::uint32_t k = 0; k < cnt; ++k)
          if (d[k] <= c.bound()) c.add(d[k], ch + k);
#endif
      }
      const std::uint32_t dups = std::bit_cast<std::uint32_t>(n.hi_min);
      if (dups > 0) {
        // A collapsed leaf: its duplicates share the representative's distance.
        // A k-NN collector keeps at most k, so at most k are offered.
        const float d = squared_distance(q[0], q[1], q[2], px(b), py(b), pz(b));
        if (d <= c.bound()) {
          const std::uint32_t base = std::bit_cast<std::uint32_t>(n.lo_max);
          const auto m = static_cast<std::uint32_t>(std::min<std::size_t>(dups, c.capacity()));
          for (std::uint32_t j = 0; j < m; ++j) c.add(d, base + j);
        }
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
    const float old = off[dim];
    const float far_rd = rd - old * old + cut * cut;
    if (far_rd <= c.bound()) {
      search_collect(near_child, rd, off, q, c);
      if (far_rd <= c.bound()) {  // a k-NN bound may have shrunk
        off[dim] = cut;
        search_collect(far_child, far_rd, off, q, c);
        off[dim] = old;
      }
      return;
    }
    node = near_child;  // far side pruned (bounds only shrink): iterate instead of recursing
  }
}

// The cached kd-tree start (Nüchter, Lingemann & Hertzberg 2007): instead of
// descending from the root, climb from the leaf that holds the seed point
// until the node's cell contains the whole ball of radius sqrt(bound) around q.
// Every point outside a node's subtree lies strictly outside its cell (the
// gaps), so no point outside that subtree can beat the bound, and the search
// below that node alone is exact. Float rounding is monotone, so a face
// distance f with fl(f²) >= bound also bounds every outside point's fl(d²).
std::uint32_t KdTree::start_node(const float* q, float bound, std::uint32_t seed_slot) const {
  if (!params_.start_at_hint_leaf || seed_slot == Neighbor::kNone) return 0;
  const std::uint32_t node = leaf_of_[seed_slot];
  const Cell& c = cells_[node];
  bool inside = true;
  for (int d = 0; d < 3; ++d) {
    const float a = q[d] - c.lo[d];
    const float b = c.hi[d] - q[d];
    inside = inside && a >= 0 && b >= 0 && a * a >= bound && b * b >= bound;
  }
  // Climbing further (to the first ancestor whose cell holds the ball, then
  // searching below it) measured slower than the root descent: only the leaf.
  return inside ? node : 0;
}

Neighbor KdTree::search_from(const float* q, std::uint32_t start, float bound, std::uint32_t seed_slot) const {
  const float* lo = start == 0 ? box_lo_ : cells_[start].lo;  // the root's cell is the box
  const float* hi = start == 0 ? box_hi_ : cells_[start].hi;
  float off[3];
  float rd = 0;
  for (int d = 0; d < 3; ++d) {
    off[d] = 0;
    if (q[d] < lo[d]) off[d] = q[d] - lo[d];
    if (q[d] > hi[d]) off[d] = q[d] - hi[d];
    rd += off[d] * off[d];
  }
  float best = bound;
  std::uint32_t best_slot = seed_slot;
  if (rd <= best) search_nn(start, rd, off, q, best, best_slot);
  if (best_slot == Neighbor::kNone) return Neighbor{};
  return Neighbor{index_[best_slot], best};
}

Neighbor KdTree::nearest_bounded(const Point3f& query, float bound_sq, std::uint32_t seed) const {
  const float q[3] = {query.x(), query.y(), query.z()};
  const std::uint32_t seed_slot = seed == Neighbor::kNone ? Neighbor::kNone : slot_of_[seed];
  if (params_.start_at_hint_leaf && seed_slot != Neighbor::kNone) {
    // Scan the seed's leaf first: its best point shrinks the bound; if the
    // ball of that radius lies inside the leaf's cell, nothing elsewhere can
    // be closer and the query is done (see start_node for why this is exact).
    const std::uint32_t leaf = leaf_of_[seed_slot];
    float best = bound_sq;
    std::uint32_t best_slot = seed_slot;
    scan_leaf(nodes_[leaf], q, best, best_slot);
    if (start_node(q, best, best_slot) == leaf) return Neighbor{index_[best_slot], best};
    return search_from(q, 0, best, best_slot);
  }
  return search_from(q, 0, bound_sq, seed_slot);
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
  if (k >= slot_of_.size()) {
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
  knn(query, max_results == 0 ? slot_of_.size() : max_results, r, out);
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
    const std::size_t begin = block * kQueryBlock;
    const std::size_t end = std::min(n, begin + kQueryBlock);
    std::uint32_t prev = Neighbor::kNone;  // previous answer in this block (original index)
    for (std::size_t j = begin; j < end; ++j) {
      const std::size_t i = order.empty() ? j : order[j];
      const Point3f& q = queries[i];
      float bound = limit;
      std::uint32_t seed = Neighbor::kNone;
      auto offer = [&](std::uint32_t cand) {
        if (cand == Neighbor::kNone || cand >= slot_of_.size()) return;
        const std::uint32_t s = slot_of_[cand];
        const float d = squared_distance(q.x(), q.y(), q.z(), px(s), py(s), pz(s));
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
  for_each_block(threads, (n + kQueryBlock - 1) / kQueryBlock, run_block);
}

void KdTree::nearest_batch(std::span<const Point3f> queries, float max_dist, std::span<Neighbor> out,
                           int threads) const {
  run_batch(queries, nullptr, max_dist, out, threads);
}

void KdTree::nearest_batch_hinted(std::span<const Point3f> queries, std::span<const std::uint32_t> hints,
                                  float max_dist, std::span<Neighbor> out, int threads) const {
  detail::check_hints("kdtree", hints.size(), queries.size());
  run_batch(queries, hints.data(), max_dist, out, threads);
}

}  // namespace rescuemap
