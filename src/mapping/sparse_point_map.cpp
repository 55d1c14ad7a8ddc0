#include "rescuemap/mapping/sparse_point_map.hpp"

#include <algorithm>
#include <cmath>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include "rescuemap/core/error.hpp"

namespace rescuemap {

namespace {
constexpr std::uint64_t kEmptyKey = ~0ull;  // packed keys use 63 bits, so this never occurs
constexpr std::int64_t kOffset = 1 << 20;   // 21 bits per axis

std::uint64_t pack(std::int64_t x, std::int64_t y, std::int64_t z) {
  // Out-of-range cells alias onto others: that only adds candidates to a list,
  // and every candidate's true distance is checked, so results stay exact.
  auto c = [](std::int64_t v) { return static_cast<std::uint64_t>(v + kOffset) & 0x1FFFFFull; };
  return c(x) | (c(y) << 21) | (c(z) << 42);
}

std::size_t slot_of(std::uint64_t key, std::size_t mask) {
  // Fibonacci hashing of the packed key (Knuth, TAOCP 6.4).
  return static_cast<std::size_t>((key * 0x9E3779B97F4A7C15ull) >> 20) & mask;
}

// Cell coordinate of v; v is widened by a relative 1e-6 of the cell at the caller,
// so a rounding step in float never hides a cell holding a neighbour.
std::int64_t cell_coord(double v, double inv_cell) { return static_cast<std::int64_t>(std::floor(v * inv_cell)); }
}  // namespace

void SparseMapParams::validate() const { require_in_range("sparse_map.min_dist", min_dist, 1e-4, 10.0); }

SparsePointMap::SparsePointMap(double min_dist) {
  require_in_range("sparse_map.min_dist", min_dist, 1e-4, 10.0);
  min_dist_ = min_dist;
  min_dist_sq_ = static_cast<float>(min_dist) * static_cast<float>(min_dist);
  inv_cell_ = 1.0 / (2.0 * min_dist);
  clear();
}

void SparsePointMap::clear() {
  points_.clear();
  next_.clear();
  slots_.assign(1024, Slot{kEmptyKey, kEmpty});
  cells_ = 0;
}

SparsePointMap::Key SparsePointMap::key_of(const Point3f& p) const {
  return pack(cell_coord(p.x(), inv_cell_), cell_coord(p.y(), inv_cell_), cell_coord(p.z(), inv_cell_));
}

std::uint32_t SparsePointMap::head(Key key) const {
  const std::size_t mask = slots_.size() - 1;
  for (std::size_t s = slot_of(key, mask);; s = (s + 1) & mask) {
    if (slots_[s].key == key) return slots_[s].head;
    if (slots_[s].key == kEmptyKey) return kEmpty;
  }
}

void SparsePointMap::grow() {
  std::vector<Slot> old(slots_.size() * 2, Slot{kEmptyKey, kEmpty});
  old.swap(slots_);
  const std::size_t mask = slots_.size() - 1;
  for (const Slot& o : old) {
    if (o.key == kEmptyKey) continue;
    std::size_t s = slot_of(o.key, mask);
    while (slots_[s].key != kEmptyKey) s = (s + 1) & mask;
    slots_[s] = o;
  }
}

void SparsePointMap::push(Key key, std::uint32_t point_index) {
  if ((cells_ + 1) * 2 > slots_.size()) grow();  // load factor <= 1/2 keeps probe chains short
  const std::size_t mask = slots_.size() - 1;
  std::size_t s = slot_of(key, mask);
  while (slots_[s].key != kEmptyKey && slots_[s].key != key) s = (s + 1) & mask;
  if (slots_[s].key == kEmptyKey) {
    slots_[s].key = key;
    slots_[s].head = kEmpty;
    ++cells_;
  }
  next_[point_index] = slots_[s].head;
  slots_[s].head = point_index;
}

template <typename Accept>
bool SparsePointMap::any_within(const Point3f& p, Accept&& accept_list) const {
  // The ball of radius d_min spans at most two cells of edge 2·d_min per axis.
  const double r = min_dist_ * (1.0 + 1e-6);
  std::int64_t lo[3], hi[3], own[3];
  for (int a = 0; a < 3; ++a) {
    lo[a] = cell_coord(p[a] - r, inv_cell_);
    hi[a] = cell_coord(p[a] + r, inv_cell_);
    own[a] = cell_coord(p[a], inv_cell_);
  }
  auto test_cell = [&](std::int64_t x, std::int64_t y, std::int64_t z) {
    return accept_list(head(pack(x, y, z)));
  };
  // The point's own cell first: when the scan re-observes mapped surface the
  // answer is usually there, and the other seven lookups are skipped.
  if (test_cell(own[0], own[1], own[2])) return true;
  for (std::int64_t x = lo[0]; x <= hi[0]; ++x)
    for (std::int64_t y = lo[1]; y <= hi[1]; ++y)
      for (std::int64_t z = lo[2]; z <= hi[2]; ++z) {
        if (x == own[0] && y == own[1] && z == own[2]) continue;
        if (test_cell(x, y, z)) return true;
      }
  return false;
}

bool SparsePointMap::has_point_within_min_dist(const Point3f& p) const {
  return any_within(p, [&](std::uint32_t j) {
    for (; j != kEmpty; j = next_[j])
      if ((points_[j] - p).squaredNorm() < min_dist_sq_) return true;
    return false;
  });
}

void SparsePointMap::append_unchecked(std::span<const Point3f> points) {
  for (const Point3f& p : points) {
    if (!p.allFinite()) continue;
    const auto idx = static_cast<std::uint32_t>(points_.size());
    points_.push_back(p);
    next_.push_back(kEmpty);
    push(key_of(p), idx);
  }
}

SparseInsertResult SparsePointMap::insert(std::span<const Point3f> scan, int threads) {
  require_in_range("threads", threads, 1, 1024);
  SparseInsertResult result;
  result.offered = scan.size();
  result.first_index = points_.size();
  // Phase 1 (read-only, parallel): test every point against M_{i-1}. A point
  // that fails here fails the full test too (the map only grows).
  std::vector<std::uint8_t> keep(scan.size(), 0);
  auto run = [&](std::size_t begin, std::size_t end) {
    for (std::size_t i = begin; i < end; ++i)
      keep[i] = scan[i].allFinite() && !has_point_within_min_dist(scan[i]) ? 1 : 0;
  };
  if (threads == 1 || scan.size() < 4096) {
    run(0, scan.size());
  } else {
    tbb::task_arena arena(threads);
    arena.execute([&] {
      tbb::parallel_for(tbb::blocked_range<std::size_t>(0, scan.size(), 2048),
                        [&](const tbb::blocked_range<std::size_t>& b) { run(b.begin(), b.end()); });
    });
  }
  // Phase 2 (serial, in scan order): a survivor joins unless a point of this
  // scan that joined before it lies within d_min. Those points are tested in a
  // small grid of their own (cache-resident, unlike the map's table), then
  // appended to the map. Deterministic for every thread count.
  const std::size_t first = points_.size();
  SparsePointMap local(min_dist_);
  for (std::size_t i = 0; i < scan.size(); ++i) {
    if (!keep[i]) continue;
    if (local.size() > 0 && local.has_point_within_min_dist(scan[i])) continue;
    local.append_unchecked(std::span<const Point3f>(&scan[i], 1));
  }
  append_unchecked(local.points());
  result.added = points_.size() - first;
  return result;
}

}  // namespace rescuemap
