#include "rescuemap/mapping/sparse_point_map.hpp"

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstdint>

#include "rescuemap/core/error.hpp"
#include "rescuemap/core/parallel.hpp"
#include "rescuemap/core/voxel_key.hpp"
#include "rescuemap/mapping/mapper_schema.hpp"

namespace rescuemap {

namespace {
// A new cell pays for this many slots of the table's incremental doubling, and
// every insert call for at least 1/64 of the old table (>= 1024 slots), so a
// doubling ends after the cells grew by a quarter (new table at <= 3/8 load, old
// one at <= 3/4) or after 64 inserts, whichever is first.
constexpr std::size_t kMigratePerCell = 4;
constexpr std::size_t kMinMigrateShift = 6;
constexpr std::size_t kMinMigrate = 1024;
// Lookahead (points) of the software prefetch of the next queries' 8 cells.
constexpr std::size_t kAhead = 8;

// Cell keys are core's packed voxel keys. Cells beyond its range (±2^20 cells)
// alias onto others: that only adds candidates to a cell's list, and every
// candidate's true distance is checked, so results stay exact.
std::uint64_t pack(std::int64_t x, std::int64_t y, std::int64_t z) { return pack_voxel(x, y, z); }

// The slot index is the low bits of core's mixing hash (a column of cells must
// not share one home slot; core/voxel_key.hpp). Low bits of one hash also mean
// a table of twice the size puts a key at home h or h + C (C the old capacity):
// the doubling drains the old table in slot order and writes the new one in two
// sequential runs.
std::size_t hash_of(std::uint64_t key) { return static_cast<std::size_t>(mix_hash(key)); }

// Occupancy filter: 4 bits per table slot, indexed by the hash's high half (the
// slot index uses the low bits), one bit set per cell. A clear bit proves the
// cell empty without touching the table.
constexpr std::size_t kFilterBitsPerSlot = 4;
std::size_t filter_bit(std::size_t h, std::size_t n_bits) { return ((h >> 32) | (h << 32)) & (n_bits - 1); }
template <typename Words>
bool filter_test(const Words& w, std::size_t h) {
  const std::size_t b = filter_bit(h, w.size() * 64);
  return (w[b >> 6] >> (b & 63)) & 1u;
}
template <typename Words>
void filter_set(Words& w, std::size_t h) {
  const std::size_t b = filter_bit(h, w.size() * 64);
  w[b >> 6] |= std::uint64_t{1} << (b & 63);
}

// Cell coordinate of v; v is widened by a relative 1e-6 of the cell at the caller,
// so a rounding step in float never hides a cell holding a neighbour.
std::int64_t cell_coord(double v, double inv_cell) { return voxel_coord(v, inv_cell); }

template <typename Table>
auto* probe(Table& t, std::uint64_t tag) {
  const std::size_t mask = t.size() - 1;
  for (std::size_t s = hash_of(tag - 1) & mask;; s = (s + 1) & mask)
    if (t[s].tag == tag || t[s].tag == 0) return &t[s];
}
}  // namespace

void SparseMapParams::validate() const { config::check(sparse_map_schema(), *this, "sparse_map."); }

SparsePointMap::SparsePointMap(double min_dist) {
  require_in_range("sparse_map.min_dist", min_dist, 1e-4, 10.0);
  min_dist_ = min_dist;
  min_dist_sq_ = static_cast<float>(min_dist) * static_cast<float>(min_dist);
  inv_cell_ = 1.0 / (2.0 * min_dist);
  clear();
}

void SparsePointMap::clear() {
  points_.release();
  buckets_.release();
  old_slots_.release();
  slots_.assign_zeroed(1024);
  filter_.assign_zeroed(1024 * kFilterBitsPerSlot / 64);
  new_filter_.release();
  cursor_ = credit_ = cells_ = 0;
  scratch_ = Scratch();
}

SparsePointMap::Key SparsePointMap::key_of(const Point3f& p) const {
  return pack(cell_coord(p.x(), inv_cell_), cell_coord(p.y(), inv_cell_), cell_coord(p.z(), inv_cell_));
}

// While the table doubles, a cell lives in the old table if its slot there is at
// or after cursor_ (not yet copied), else in the new one. A cell created in that
// time goes to the old table when its free slot there lies at or after the
// cursor, so the new table is only written behind the cursor (pages touched in order).
const SparsePointMap::Slot* SparsePointMap::find(Key key) const {
  if (!filter_test(filter_, hash_of(key))) return nullptr;
  const std::uint64_t tag = key + 1;
  if (!old_slots_.empty()) {
    const std::size_t mask = old_slots_.size() - 1;
    const std::size_t h = hash_of(key) & mask;
    bool wrapped = false;
    for (std::size_t s = h;;) {
      const Slot& o = old_slots_[s];
      if (o.tag == tag) {
        if (s >= cursor_) return &o;
        break;  // copied: the live slot is in the new table
      }
      if (o.tag == 0) {
        // Not in the old table; a cell whose home is ahead of the cursor can
        // only be in the new one if its probe wrapped around.
        if (!wrapped && h >= cursor_) return nullptr;
        break;
      }
      s = (s + 1) & mask;
      wrapped = wrapped || s == 0;
    }
  }
  const Slot* s = probe(slots_, tag);
  return s->tag == tag ? s : nullptr;
}

void SparsePointMap::prefetch(Key key) const {
  const std::size_t h = hash_of(key);
  if (!filter_test(filter_, h)) return;
  if (!old_slots_.empty() && (h & (old_slots_.size() - 1)) >= cursor_)
    __builtin_prefetch(&old_slots_[h & (old_slots_.size() - 1)]);
  else
    __builtin_prefetch(&slots_[h & (slots_.size() - 1)]);
}

void SparsePointMap::migrate(std::size_t n_slots) {
  if (old_slots_.empty()) return;
  const std::size_t cap = old_slots_.size();
  const std::size_t end = std::min(cap, cursor_ + n_slots);
  // Touch the two destination runs' pages in order (a write each: one fault per
  // page, not a zero-page read fault and then a write fault).
  constexpr std::size_t kPerPage = 4096 / sizeof(Slot);
  for (std::size_t s = cursor_; s < end; s += kPerPage)
    for (std::size_t d : {s, s + cap}) {
      volatile std::uint32_t* u = &slots_[d].count;
      *u = *u;
    }
  for (std::size_t s = cursor_; s < end; ++s) {
    const Slot& o = old_slots_[s];
    if (o.tag == 0) continue;
    *probe(slots_, o.tag) = o;
    filter_set(new_filter_, hash_of(o.tag - 1));
  }
  cursor_ = end;
  if (cursor_ == cap) {
    old_slots_.release();
    filter_ = std::move(new_filter_);
    new_filter_.release();
    cursor_ = 0;
    credit_ = 0;
  }
}

SparsePointMap::Slot& SparsePointMap::find_or_insert(Key key) {
  if (old_slots_.empty() && (cells_ + 1) * 2 > slots_.size()) {
    // Load 1/2 reached: start doubling. The new table is fresh zero pages (no
    // memset); it is filled by migrate(), a few slots per new cell.
    old_slots_ = std::move(slots_);
    slots_.assign_zeroed(old_slots_.size() * 2);
    new_filter_.assign_zeroed(slots_.size() * kFilterBitsPerSlot / 64);
    cursor_ = credit_ = 0;
  }
  if (!old_slots_.empty()) {
    // Pay the migration's debt before probing (the slot returned stays valid).
    if (credit_ >= 256 || (cells_ + 1) * 2 > slots_.size()) {
      migrate((cells_ + 1) * 2 > slots_.size() ? old_slots_.size() : credit_);
      credit_ = 0;
    }
  }
  const std::uint64_t tag = key + 1;
  if (!old_slots_.empty()) {
    const std::size_t mask = old_slots_.size() - 1;
    std::size_t s = hash_of(key) & mask;
    while (old_slots_[s].tag != tag && old_slots_[s].tag != 0) s = (s + 1) & mask;
    Slot& o = old_slots_[s];
    if (o.tag == tag && s >= cursor_) return o;
    if (o.tag == 0 && s >= cursor_) {
      o = Slot{tag, kEmpty, 0};
      ++cells_;
      credit_ += kMigratePerCell;
      filter_set(filter_, hash_of(key));  // new_filter_ gets it when the slot is copied
      return o;
    }
    // Copied already, or its free slot lies behind the cursor: the new table.
  }
  Slot* s = probe(slots_, tag);
  if (s->tag == 0) {
    *s = Slot{tag, kEmpty, 0};
    ++cells_;
    filter_set(filter_, hash_of(key));
    if (!old_slots_.empty()) {
      credit_ += kMigratePerCell;
      filter_set(new_filter_, hash_of(key));
    }
  }
  return *s;
}

namespace {
// Appends p to the cell of slot s (a new bucket when the newest one is full).
template <typename Slot, typename Buckets>
void cell_add(Slot& s, Buckets& buckets, const Point3f& p, std::uint32_t per_bucket, std::uint32_t none) {
  const std::uint32_t fill = s.count % per_bucket;
  if (fill == 0) {
    typename Buckets::value_type b{};
    b.next = s.count == 0 ? none : s.head;
    s.head = static_cast<std::uint32_t>(buckets.size());
    buckets.push_back(b);
  }
  float* xyz = buckets[s.head].xyz + 3 * fill;
  xyz[0] = p.x();
  xyz[1] = p.y();
  xyz[2] = p.z();
  ++s.count;
}

// True if a point of the cell of slot s lies strictly closer than sqrt(d2) to p.
// The distance is the brute-force definition's expression (Eigen, float).
template <typename Slot, typename Buckets>
bool cell_has_within(const Slot& s, const Buckets& buckets, const Point3f& p, float d2, std::uint32_t per_bucket) {
  std::uint32_t k = (s.count - 1) % per_bucket + 1;  // points in the newest bucket
  for (std::uint32_t b = s.head, left = s.count; left > 0; left -= k, k = per_bucket) {
    const auto& bucket = buckets[b];
    for (std::uint32_t i = 0; i < k; ++i)
      if ((Eigen::Map<const Point3f>(bucket.xyz + 3 * i) - p).squaredNorm() < d2) return true;
    b = bucket.next;
  }
  return false;
}
}  // namespace

void SparsePointMap::add_point(const Point3f& p) {
  points_.push_back(p);
  cell_add(find_or_insert(key_of(p)), buckets_, p, kPerBucket, kEmpty);
}

template <typename SlotOf>
bool SparsePointMap::any_within(const Point3f& p, SlotOf&& slot_of, const MappedArray<Bucket>& buckets) const {
  // The ball of radius d_min spans at most two cells of edge 2·d_min per axis.
  const double r = min_dist_ * (1.0 + 1e-6);
  std::int64_t lo[3], hi[3], own[3];
  for (int a = 0; a < 3; ++a) {
    lo[a] = cell_coord(p[a] - r, inv_cell_);
    hi[a] = cell_coord(p[a] + r, inv_cell_);
    own[a] = cell_coord(p[a], inv_cell_);
  }
  auto test_cell = [&](std::int64_t x, std::int64_t y, std::int64_t z) {
    const Slot* s = slot_of(pack(x, y, z));
    return s != nullptr && cell_has_within(*s, buckets, p, min_dist_sq_, kPerBucket);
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

void SparsePointMap::prefetch_ball(const Point3f& p) const {
  if (!p.allFinite()) return;
  const double r = min_dist_ * (1.0 + 1e-6);
  std::int64_t lo[3], hi[3];
  for (int a = 0; a < 3; ++a) {
    lo[a] = cell_coord(p[a] - r, inv_cell_);
    hi[a] = cell_coord(p[a] + r, inv_cell_);
  }
  for (std::int64_t x = lo[0]; x <= hi[0]; ++x)
    for (std::int64_t y = lo[1]; y <= hi[1]; ++y)
      for (std::int64_t z = lo[2]; z <= hi[2]; ++z) prefetch(pack(x, y, z));
}

void SparsePointMap::prefetch_own_bucket(const Point3f& p) const {
  if (!p.allFinite()) return;
  if (const Slot* s = find(key_of(p))) __builtin_prefetch(&buckets_[s->head]);
}

bool SparsePointMap::near_map_point(const Point3f& p) const {
  return any_within(p, [&](Key k) { return find(k); }, buckets_);
}

bool SparsePointMap::has_point_within_min_dist(const Point3f& p) const { return near_map_point(p); }

void SparsePointMap::append_unchecked(std::span<const Point3f> points) {
  require_in_range("sparse map size", static_cast<double>(points_.size() + points.size()), 0.0,
                   static_cast<double>(kEmpty - 1));
  points_.reserve(points_.size() + points.size());
  // Two prefetch stages as in insert(): the slot of the point 2·kAhead on (in the table
  // being filled; a doubling may replace it meanwhile, which only makes a prefetch miss),
  // then the newest bucket of the point kAhead on (its slot is in cache by then; a cell
  // not seen yet has none, and its new bucket goes at the end of buckets_).
  const std::size_t n = points.size();
  for (std::size_t i = 0; i < n; ++i) {
    if (i + 2 * kAhead < n && points[i + 2 * kAhead].allFinite())
      __builtin_prefetch(&slots_[hash_of(key_of(points[i + 2 * kAhead])) & (slots_.size() - 1)]);
    if (i + kAhead < n) prefetch_own_bucket(points[i + kAhead]);
    if (points[i].allFinite()) add_point(points[i]);
  }
  migrate(std::max({credit_, kMinMigrate, old_slots_.size() >> kMinMigrateShift}));
  credit_ = 0;
}

void SparsePointMap::replace_unchecked(std::span<const Point3f> points) {
  const std::span<const Point3f> own = this->points();
  if (!points.empty() && !own.empty() && points.data() < own.data() + own.size() && own.data() < points.data() + points.size())
    throw InvalidArgument("SparsePointMap::replace_unchecked: the new points must not be the map's own storage");
  // The table the map holds now (load below 1/2 for as many cells as it has: the
  // moved points fill about as many; a few more than fit start a doubling, as always),
  // emptied in place, then filled as append_unchecked fills.
  const std::size_t want = std::bit_ceil(std::max<std::size_t>(1024, 2 * (cells_ + 1)));
  old_slots_.release();
  new_filter_.release();
  cursor_ = credit_ = cells_ = 0;
  slots_.reset_zeroed(want);
  filter_.reset_zeroed(want * kFilterBitsPerSlot / 64);
  points_.clear();
  buckets_.clear();
  append_unchecked(points);
}

SparseInsertResult SparsePointMap::insert(std::span<const Point3f> scan, int threads,
                                          std::vector<std::uint32_t>* joined) {
  require_in_range("threads", threads, 1, 1024);
  require_in_range("sparse map size", static_cast<double>(points_.size() + scan.size()), 0.0,
                   static_cast<double>(kEmpty - 1));
  SparseInsertResult result;
  result.offered = scan.size();
  result.first_index = points_.size();
  // Phase 1 (read-only, parallel): test every point against M_{i-1}. A point
  // that fails here fails the full test too (the map only grows). Software
  // prefetch in two stages, so the cache misses of several queries overlap: the
  // table slots of the 8 cells of the point 2·kAhead places on, then the bucket
  // of the own cell of the point kAhead places on (its slot is in cache by then).
  std::vector<std::uint8_t>& keep = scratch_.keep;
  keep.assign(scan.size(), 0);
  auto run = [&](std::size_t begin, std::size_t end) {
    for (std::size_t i = begin; i < end; ++i) {
      if (i + 2 * kAhead < end) prefetch_ball(scan[i + 2 * kAhead]);
      if (i + kAhead < end) prefetch_own_bucket(scan[i + kAhead]);
      keep[i] = scan[i].allFinite() && !near_map_point(scan[i]) ? 1 : 0;
    }
  };
  if (threads == 1 || scan.size() < 4096) {
    run(0, scan.size());
  } else {
    for_each_range(threads, scan.size(), 2048, run);
  }
  // Phase 2 (serial, in scan order): a survivor joins unless a point of this
  // scan that joined before it lies within d_min. Those points are tested in a
  // small grid of their own (cache-resident, unlike the map's table; sized for
  // all survivors, so it never grows), appended to points_ as they join, and
  // entered into the map's cells afterwards. Deterministic for every thread count.
  const std::size_t first = points_.size();
  std::size_t survivors = 0;
  for (std::uint8_t k : keep) survivors += k;
  std::size_t cap = 64;
  while (cap < 2 * survivors) cap *= 2;
  MappedArray<Slot>& local = scratch_.slots;
  MappedArray<Bucket>& local_buckets = scratch_.buckets;
  local.reset_zeroed(cap);
  local_buckets.clear();
  auto local_slot = [&](Key k) -> const Slot* {
    const Slot* s = probe(local, k + 1);
    return s->tag != 0 ? s : nullptr;
  };
  if (joined != nullptr) joined->clear();
  for (std::size_t i = 0; i < scan.size(); ++i) {
    if (!keep[i]) continue;
    const Point3f& p = scan[i];
    if (any_within(p, local_slot, local_buckets)) continue;
    points_.push_back(p);
    if (joined != nullptr) joined->push_back(static_cast<std::uint32_t>(i));
    const Key k = key_of(p);
    Slot* s = probe(local, k + 1);
    if (s->tag == 0) *s = Slot{k + 1, kEmpty, 0};
    cell_add(*s, local_buckets, p, kPerBucket, kEmpty);
  }
  // The joined points into the map's cells (their slots prefetched ahead).
  const std::size_t end = points_.size();
  for (std::size_t idx = first; idx < end; ++idx) {
    if (idx + kAhead < end) prefetch(key_of(points_[idx + kAhead]));
    cell_add(find_or_insert(key_of(points_[idx])), buckets_, points_[idx], kPerBucket, kEmpty);
  }
  migrate(std::max({credit_, kMinMigrate, old_slots_.size() >> kMinMigrateShift}));
  credit_ = 0;
  result.added = end - first;
  return result;
}

}  // namespace rescuemap
