#include "rescuemap/search/incremental_index.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>
#include <type_traits>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include "rescuemap/core/error.hpp"
#include "rescuemap/search/detail/checks.hpp"
#include "rescuemap/search/detail/collectors.hpp"
#include "rescuemap/search/distance.hpp"

// History (bench/bench_incremental_index.cpp, 2M-point map + 100k-point scan):
// the first version was a kd-tree with bucket leaves, leaf splits and
// scapegoat rebuilds: 680 ms per add on the loaded machine (rebuilds of large
// out-of-balance subtrees, one heap vector per leaf). The voxel hash has no
// rebalancing at all. Sweep (same bench, thread CPU time, loaded machine,
// 2026-12-14): cell 0.1 m with 4 sub-cells per edge: add 41 ms, 1-NN 76 ms;
// 2 sub-cells: add 35 ms, 1-NN 66 ms (the default); 1 sub-cell: 73 ms;
// 0.05 m cells: 99 ms; 0.2 m cells with 8 sub-cells: 126 ms. Scanning the
// sub-cells in vectorised chunks of 16 gave 105 -> 76 ms at 4 sub-cells.
// The static kdtree over the same points: ~30 ms (see docs/benchmarks.md).

namespace rescuemap {

namespace {
constexpr std::size_t kBatchBlock = 256;
constexpr std::int64_t kEmpty = -1;
constexpr std::int32_t kCoordLimit = 1 << 20;  // cell coordinates in (-2^20, 2^20): 21 bits each in the key

std::int64_t pack(const std::int32_t* c) {
  return (static_cast<std::int64_t>(c[0] + kCoordLimit) << 42) | (static_cast<std::int64_t>(c[1] + kCoordLimit) << 21) |
         static_cast<std::int64_t>(c[2] + kCoordLimit);
}

std::size_t hash_of(std::int64_t key, std::size_t mask) {
  // Fibonacci hashing (Knuth, TAOCP 6.4): the high bits of key * 2^64/phi.
  const std::uint64_t h = static_cast<std::uint64_t>(key) * 0x9E3779B97F4A7C15ULL;
  return static_cast<std::size_t>(h >> 32) & mask;
}

// 1-NN collector: the best (d², index) within the bound.
struct NearestCollector {
  float best;
  std::uint32_t index = Neighbor::kNone;
  float bound() const { return best; }
};
}  // namespace

void IncrementalIndexParams::validate() const {
  require_in_range("incremental.cell_size", cell_size, 1e-4, 1e4);
  require_in_range("incremental.sub_cells", sub_cells, 1, 16);
  require_in_range("incremental.leaf_size", leaf_size, 1, 256);
  require_in_range("incremental.max_leaf", max_leaf, leaf_size, 4096);
}

IncrementalIndex::IncrementalIndex(IncrementalIndexParams params) : params_(params) {
  params_.validate();
  cell_ = static_cast<float>(params_.cell_size);
  inv_cell_ = static_cast<float>(1.0 / params_.cell_size);
}

void IncrementalIndex::clear() {
  points_.clear();
  cells_.clear();
  keys_.clear();
  slots_.clear();
  margin_ = 0;
}

void IncrementalIndex::build(std::span<const Point3f> points) {
  detail::check_build_input("incremental", points);
  clear();
  add(points);
}

void IncrementalIndex::cell_of(const float* p, std::int32_t* c) const {
  for (int d = 0; d < 3; ++d) c[d] = static_cast<std::int32_t>(std::floor(p[d] * inv_cell_));
}

void IncrementalIndex::rehash(std::size_t capacity) {
  keys_.assign(capacity, kEmpty);
  slots_.assign(capacity, 0);
  const std::size_t mask = capacity - 1;
  for (std::uint32_t s = 0; s < cells_.size(); ++s) {
    const std::int64_t key = pack(cells_[s].c);
    std::size_t h = hash_of(key, mask);
    while (keys_[h] != kEmpty) h = (h + 1) & mask;
    keys_[h] = key;
    slots_[h] = s;
  }
}

std::uint32_t IncrementalIndex::find(std::int64_t key) const {
  const std::size_t mask = keys_.size() - 1;
  for (std::size_t h = hash_of(key, mask);; h = (h + 1) & mask) {
    if (keys_[h] == key) return slots_[h];
    if (keys_[h] == kEmpty) return Neighbor::kNone;
  }
}

std::uint32_t IncrementalIndex::find_or_insert(std::int64_t key, const std::int32_t* c) {
  if (2 * (cells_.size() + 1) > keys_.size()) rehash(std::max<std::size_t>(1024, 2 * keys_.size()));
  const std::size_t mask = keys_.size() - 1;
  std::size_t h = hash_of(key, mask);
  for (; keys_[h] != kEmpty; h = (h + 1) & mask)
    if (keys_[h] == key) return slots_[h];
  keys_[h] = key;
  const auto s = static_cast<std::uint32_t>(cells_.size());
  slots_[h] = s;
  Cell cell;
  for (int d = 0; d < 3; ++d) cell.c[d] = c[d];
  cells_.push_back(std::move(cell));
  if (s == 0) {
    for (int d = 0; d < 3; ++d) occ_lo_[d] = occ_hi_[d] = c[d];
  } else {
    for (int d = 0; d < 3; ++d) {
      occ_lo_[d] = std::min(occ_lo_[d], c[d]);
      occ_hi_[d] = std::max(occ_hi_[d], c[d]);
    }
  }
  return s;
}

void IncrementalIndex::add(std::span<const Point3f> points) {
  if (points.empty()) return;
  if (points_.size() + points.size() >= Neighbor::kNone)
    throw InvalidArgument("incremental: too many points for 32-bit indices");
  const double limit = static_cast<double>(kCoordLimit - 1) * params_.cell_size;
  for (std::size_t i = 0; i < points.size(); ++i) {
    if (!points[i].allFinite())
      throw InvalidArgument("incremental: added point " + std::to_string(i) + " has a non-finite coordinate");
    if (points[i].cwiseAbs().maxCoeff() >= limit)
      throw InvalidArgument("incremental: added point " + std::to_string(i) + " is out of range: |coordinate| must be < " +
                            std::to_string(limit) + " m (2^20 cells of " + std::to_string(params_.cell_size) + " m)");
  }
  const auto base = static_cast<std::uint32_t>(points_.size());
  points_.insert(points_.end(), points.begin(), points.end());
  // Size the table for the worst case of this batch up front: no rehash in the loop.
  std::size_t capacity = std::max<std::size_t>(1024, keys_.size());
  while (capacity < 2 * (cells_.size() + points.size())) capacity *= 2;
  if (capacity != keys_.size()) rehash(capacity);
  if (cells_.capacity() < cells_.size() + points.size())
    cells_.reserve(std::max(cells_.size() + points.size(), 2 * cells_.capacity()));
  std::vector<std::uint32_t>& dirty = scratch_dirty_;
  dirty.clear();
  float max_abs = 0;
  for (std::size_t i = 0; i < points.size(); ++i) {
    const float p[3] = {points[i].x(), points[i].y(), points[i].z()};
    max_abs = std::max(max_abs, points[i].cwiseAbs().maxCoeff());
    std::int32_t c[3];
    cell_of(p, c);
    const std::uint32_t s = find_or_insert(pack(c), c);
    Cell& cell = cells_[s];
    if (cell.sorted == cell.idx.size()) dirty.push_back(s);  // first new point of this cell in this batch
    cell.x.push_back(p[0]);
    cell.y.push_back(p[1]);
    cell.z.push_back(p[2]);
    cell.idx.push_back(base + static_cast<std::uint32_t>(i));
  }
  // floor(p / cell) is rounded: a point may sit a few ulps outside its cell's
  // nominal faces. Cell- and ring-level pruning is widened by this margin; the
  // sub-cell boxes that decide the final scans are tight, computed from points.
  margin_ = std::max(margin_, 1e-3F * cell_ + 4e-6F * max_abs);
  for (const std::uint32_t s : dirty) sort_cell(cells_[s]);
}

// Counting sort of the cell's points by sub-cell, then one tight box per
// non-empty sub-cell. O(points in the cell).
void IncrementalIndex::sort_cell(Cell& cell) {
  const auto n = static_cast<std::uint32_t>(cell.idx.size());
  const auto S = static_cast<std::uint32_t>(params_.sub_cells);
  const std::uint32_t subs = S * S * S;
  const float sub_inv = inv_cell_ * static_cast<float>(S);
  float origin[3];
  for (int d = 0; d < 3; ++d) origin[d] = static_cast<float>(cell.c[d]) * cell_;
  scratch_u_.resize(n);  // sub-cell id per point
  const float* coord[3] = {cell.x.data(), cell.y.data(), cell.z.data()};
  for (std::uint32_t i = 0; i < n; ++i) {
    std::uint32_t id = 0;
    for (int d = 0; d < 3; ++d) {
      const float t = (coord[d][i] - origin[d]) * sub_inv;
      const auto s = static_cast<std::uint32_t>(std::clamp(t, 0.0F, static_cast<float>(S - 1)));
      id = id * S + s;
    }
    scratch_u_[i] = id;
  }
  scratch_count_.assign(subs + 1, 0);
  for (std::uint32_t i = 0; i < n; ++i) ++scratch_count_[scratch_u_[i] + 1];
  for (std::uint32_t s = 0; s < subs; ++s) scratch_count_[s + 1] += scratch_count_[s];
  // scratch_f_ holds x, y, z of the sorted order; the index array is permuted through a copy.
  scratch_f_.resize(3 * static_cast<std::size_t>(n));
  std::vector<std::uint32_t>& idx = scratch_idx_;
  idx.resize(n);
  std::vector<std::uint32_t>& pos = scratch_pos_;
  pos.assign(scratch_count_.begin(), scratch_count_.end() - 1);
  for (std::uint32_t i = 0; i < n; ++i) {
    const std::uint32_t j = pos[scratch_u_[i]]++;
    scratch_f_[j] = cell.x[i];
    scratch_f_[n + j] = cell.y[i];
    scratch_f_[2 * static_cast<std::size_t>(n) + j] = cell.z[i];
    idx[j] = cell.idx[i];
  }
  std::copy(scratch_f_.begin(), scratch_f_.begin() + n, cell.x.begin());
  std::copy(scratch_f_.begin() + n, scratch_f_.begin() + 2 * n, cell.y.begin());
  std::copy(scratch_f_.begin() + 2 * n, scratch_f_.begin() + 3 * n, cell.z.begin());
  std::copy(idx.begin(), idx.end(), cell.idx.begin());
  cell.subs.clear();
  for (std::uint32_t s = 0; s < subs; ++s) {
    const std::uint32_t b = scratch_count_[s], e = scratch_count_[s + 1];
    if (b == e) continue;
    Sub sub{{cell.x[b], cell.y[b], cell.z[b]}, {cell.x[b], cell.y[b], cell.z[b]}, b, e};
    for (std::uint32_t i = b + 1; i < e; ++i) {
      const float p[3] = {cell.x[i], cell.y[i], cell.z[i]};
      for (int d = 0; d < 3; ++d) {
        sub.lo[d] = std::min(sub.lo[d], p[d]);
        sub.hi[d] = std::max(sub.hi[d], p[d]);
      }
    }
    cell.subs.push_back(sub);
  }
  cell.sorted = n;
}

std::size_t IncrementalIndex::max_cell_points() const {
  std::size_t m = 0;
  for (const Cell& c : cells_) m = std::max(m, c.idx.size());
  return m;
}

void IncrementalIndex::check(const Point3f& q) const { detail::check_query("incremental", !cells_.empty(), q); }

// Ring walk (see the header). Collect has bound() (a squared distance) and is
// either the NearestCollector or a k-NN / radius collector with add().
template <typename Collect>
void IncrementalIndex::search(const float* q, Collect& col) const {
  std::int32_t c[3];
  cell_of(q, c);
  for (int d = 0; d < 3; ++d) c[d] = std::clamp(c[d], -kCoordLimit + 1, kCoordLimit - 1);
  std::int32_t kmax = 0;
  for (int d = 0; d < 3; ++d) kmax = std::max({kmax, c[d] - occ_lo_[d], occ_hi_[d] - c[d]});
  auto box_d2 = [&](const float* lo, const float* hi) {
    float r = 0;
    for (int d = 0; d < 3; ++d) {
      const float v = std::max({lo[d] - q[d], q[d] - hi[d], 0.0F});
      r += v * v;
    }
    return r;
  };
  auto visit_cell = [&](const std::int32_t* cc) {
    float lo[3], hi[3];
    for (int d = 0; d < 3; ++d) {
      lo[d] = static_cast<float>(cc[d]) * cell_ - margin_;
      hi[d] = static_cast<float>(cc[d] + 1) * cell_ + margin_;
    }
    if (box_d2(lo, hi) > col.bound()) return;
    const std::uint32_t s = find(pack(cc));
    if (s == Neighbor::kNone) return;
    const Cell& cell = cells_[s];
    const float* xs = cell.x.data();
    const float* ys = cell.y.data();
    const float* zs = cell.z.data();
    for (const Sub& sub : cell.subs) {
      if (box_d2(sub.lo, sub.hi) > col.bound()) continue;
      if constexpr (std::is_same_v<Collect, NearestCollector>) {
        float best = col.best;
        std::uint32_t best_i = Neighbor::kNone;
        std::uint32_t i = sub.begin;
        // Chunks of 16: distances and their minimum vectorise; the branch is
        // taken only when a chunk improves the bound.
        for (; i + 16 <= sub.end; i += 16) {
          float dd[16];
          for (std::uint32_t k = 0; k < 16; ++k)
            dd[k] = squared_distance(q[0], q[1], q[2], xs[i + k], ys[i + k], zs[i + k]);
          float m = dd[0];
          for (std::uint32_t k = 1; k < 16; ++k) m = std::min(m, dd[k]);
          if (m <= best) {
            std::uint32_t k = 0;
            while (dd[k] != m) ++k;
            best = m;
            best_i = i + k;
          }
        }
        for (; i < sub.end; ++i) {
          const float dd = squared_distance(q[0], q[1], q[2], xs[i], ys[i], zs[i]);
          if (dd <= best) {
            best = dd;
            best_i = i;
          }
        }
        if (best_i != Neighbor::kNone) {
          col.best = best;
          col.index = cell.idx[best_i];
        }
      } else {
        for (std::uint32_t i = sub.begin; i < sub.end; ++i) {
          const float dd = squared_distance(q[0], q[1], q[2], xs[i], ys[i], zs[i]);
          if (dd <= col.bound()) col.add(dd, cell.idx[i]);
        }
      }
    }
  };
  for (std::int32_t k = 0; k <= kmax; ++k) {
    if (k > 0) {
      // Points of ring k are at least this far: q to the faces of the block of rings < k.
      float lb = std::numeric_limits<float>::infinity();
      for (int d = 0; d < 3; ++d) {
        lb = std::min(lb, q[d] - static_cast<float>(c[d] - k + 1) * cell_);
        lb = std::min(lb, static_cast<float>(c[d] + k) * cell_ - q[d]);
      }
      lb -= margin_;
      if (lb > 0 && lb * lb > col.bound()) break;
    }
    std::int32_t lo[3], hi[3];
    for (int d = 0; d < 3; ++d) {
      lo[d] = std::max(c[d] - k, occ_lo_[d]);
      hi[d] = std::min(c[d] + k, occ_hi_[d]);
    }
    std::int32_t cc[3];
    for (cc[0] = lo[0]; cc[0] <= hi[0]; ++cc[0]) {
      const bool edge_x = cc[0] == c[0] - k || cc[0] == c[0] + k;
      for (cc[1] = lo[1]; cc[1] <= hi[1]; ++cc[1]) {
        const bool edge_xy = edge_x || cc[1] == c[1] - k || cc[1] == c[1] + k;
        if (edge_xy) {
          for (cc[2] = lo[2]; cc[2] <= hi[2]; ++cc[2]) visit_cell(cc);
        } else {
          // Interior column: only the two cells on the ring's z faces.
          if (lo[2] == c[2] - k && lo[2] <= hi[2]) {
            cc[2] = c[2] - k;
            visit_cell(cc);
          }
          if (k > 0 && hi[2] == c[2] + k && lo[2] <= hi[2]) {
            cc[2] = c[2] + k;
            visit_cell(cc);
          }
        }
      }
    }
  }
}

Neighbor IncrementalIndex::nearest(const Point3f& query, float max_dist) const {
  check(query);
  detail::check_distance("incremental", "max_dist", max_dist);
  const float q[3] = {query.x(), query.y(), query.z()};
  NearestCollector col{squared_limit(max_dist)};
  search(q, col);
  if (col.index == Neighbor::kNone) return Neighbor{};
  return Neighbor{col.index, col.best};
}

void IncrementalIndex::knn(const Point3f& query, std::size_t k, float max_dist, std::vector<Neighbor>& out) const {
  check(query);
  detail::check_distance("incremental", "max_dist", max_dist);
  out.clear();
  if (k == 0) return;
  const float q[3] = {query.x(), query.y(), query.z()};
  const float limit = squared_limit(max_dist);
  if (k >= points_.size()) {
    detail::AllCollector c{limit, out};
    search(q, c);
    detail::sort_by_distance(out);
  } else {
    out.reserve(k);
    detail::KnnCollector c{k, limit, out};
    search(q, c);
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
  if (cells_.empty()) throw std::logic_error("incremental: query before build()");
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
      NearestCollector col{limit};
      if (params_.chain_hints && prev != Neighbor::kNone) {
        // The previous answer's distance is an exact starting bound (the cached kd-tree idea).
        const float d = squared_distance(queries[i], points_[prev]);
        if (d <= col.best) {
          col.best = d;
          col.index = prev;
        }
      }
      search(q, col);
      out[i] = col.index == Neighbor::kNone ? Neighbor{} : Neighbor{col.index, col.best};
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

}  // namespace rescuemap
