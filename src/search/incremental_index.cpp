#include "rescuemap/search/incremental_index.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <memory>
#include <utility>
#include <string>
#include <type_traits>


#include "rescuemap/core/error.hpp"
#include "rescuemap/core/mapped_array.hpp"
#include "rescuemap/core/parallel.hpp"
#include "rescuemap/core/voxel_key.hpp"
#include "rescuemap/search/detail/checks.hpp"
#include "rescuemap/search/detail/collectors.hpp"
#include "rescuemap/search/distance.hpp"

namespace rescuemap {

namespace {
constexpr std::size_t kBatchBlock = 256;
constexpr std::int64_t kEmpty = -1;
constexpr std::int32_t kCoordLimit = kVoxelPackLimit;  // cell coordinates in (-2^20, 2^20): one exact key each
constexpr std::uint32_t kSlots = 64;            // slots per leaf block
constexpr std::uint32_t kLane = 16;             // 1-NN scan chunk (16 floats: one AVX-512 / two AVX2 registers)
// A child reference: an inner node's id, or a leaf: kLeafBit | chain bit |
// points in the head block (7 bits) | head block id (23 bits). The count sits
// in the reference so that a leaf scan reads only the lines it needs (with the
// count in the block, its header line was the most frequent miss, perf).
constexpr std::uint32_t kLeafBit = 0x80000000U;
constexpr std::uint32_t kChainBit = 0x40000000U;  // the head block has a next block
constexpr std::uint32_t kIdMask = 0x007FFFFFU;
constexpr std::uint32_t kMaxBlocks = kIdMask;    // id kIdMask is reserved (kNil)
constexpr std::uint32_t kNil = 0xFFFFFFFFU;      // an empty child
constexpr std::uint32_t leaf_ref(std::uint32_t block, std::uint32_t count, bool chained) {
  return kLeafBit | (chained ? kChainBit : 0U) | (count << 23) | block;
}
constexpr std::uint32_t ref_block(std::uint32_t ref) { return ref & kIdMask; }
constexpr std::uint32_t ref_count(std::uint32_t ref) { return (ref >> 23) & 127U; }
constexpr bool ref_chained(std::uint32_t ref) { return (ref & kChainBit) != 0; }
constexpr float kInf = std::numeric_limits<float>::infinity();

// Cell keys are core's exact voxel keys (bit 63 clear, so kEmpty never collides).
std::int64_t pack(const std::int32_t* c) { return static_cast<std::int64_t>(pack_voxel(c[0], c[1], c[2])); }

std::size_t hash_of(std::int64_t key, std::size_t mask) {
  return static_cast<std::size_t>(mix_hash(static_cast<std::uint64_t>(key))) & mask;
}

float box_d2(const float* q, const float* lo, const float* hi) {
  float r = 0;
  for (int d = 0; d < 3; ++d) {
    const float v = std::max({lo[d] - q[d], q[d] - hi[d], 0.0F});
    r += v * v;
  }
  return r;
}

// Memory mapped in 2 MB huge pages (MADV_HUGEPAGE; THP in "madvise" mode is
// the Debian default). Why: every fresh 4 KB page costs a fault, measured at
// 17 us on the development VM (100 MB touched: 440 ms with 4 KB pages, 12 ms
// with huge pages), which made page faults most of an add's time.
// The storage is core's MappedArray (growth by mremap) and the paged pools below,
// both in such mappings (detail::map_pages aligns 2 MB requests to 2 MB).
constexpr std::size_t kHuge = std::size_t{2} << 20;

// Fixed-size pages: elements never move when the pool grows (references into
// it stay valid, and growth copies nothing).
template <typename T, unsigned kLog>
class HugePool {
  static_assert(std::is_trivially_destructible_v<T>);

 public:
  HugePool() = default;
  HugePool(const HugePool&) = delete;
  HugePool& operator=(const HugePool&) = delete;
  ~HugePool() {
    for (T* p : pages_) detail::unmap_pages(p, kPageBytes);
  }
  T& operator[](std::uint32_t i) { return pages_[i >> kLog][i & kMask]; }
  const T& operator[](std::uint32_t i) const { return pages_[i >> kLog][i & kMask]; }
  std::uint32_t size() const { return size_; }
  std::uint32_t push(const T& v) {
    if ((size_ >> kLog) == pages_.size()) pages_.push_back(static_cast<T*>(detail::map_pages(kPageBytes)));
    new (&(*this)[size_]) T(v);
    return size_++;
  }

 private:
  static constexpr std::uint32_t kMask = (1U << kLog) - 1;
  static constexpr std::size_t kPageBytes = (sizeof(T) * (std::size_t{1} << kLog) + kHuge - 1) / kHuge * kHuge;
  std::vector<T*> pages_;
  std::uint32_t size_ = 0;
};

// 1-NN collector: the best (d², index) within the bound.
struct NearestCollector {
  float best;
  std::uint32_t index = Neighbor::kNone;
  float bound() const { return best; }
};
}  // namespace

// A leaf: a chain of blocks (the head first; the others full: leaf_cap
// points). Chains longer than one block only hold points that cannot be split
// (all equal coordinates). 1 KB: 2048 blocks fill one 2 MB page.
// Chunks of 16 slots as x[16] y[16] z[16] (as the static kd-tree's leaves):
// a chunk's coordinates are three adjacent cache lines, which the adjacent-line
// prefetch fetches together (against separate x[32] y[32] z[32] arrays:
// neutral within the noise, kept for the shorter memory runs).
struct alignas(64) LeafBlock {
  float c[kSlots / kLane][3][kLane];  // unused slots at +inf
  std::uint32_t idx[kSlots];
  float x(std::uint32_t s) const { return c[s / kLane][0][s % kLane]; }
  float y(std::uint32_t s) const { return c[s / kLane][1][s % kLane]; }
  float z(std::uint32_t s) const { return c[s / kLane][2][s % kLane]; }
};

// An inner node of a cell's tree: the split (left: p[dim] < split) and the
// tight boxes of both children, so one cache line decides which to enter.
struct alignas(64) TreeNode {
  float lo[2][3];
  float hi[2][3];
  std::uint32_t child[2];  // node id, or head block | kLeafBit
  float split;
  std::uint32_t dim;
};

struct CellRec {
  std::int32_t c[3];  // integer cell coordinates
  std::uint32_t root;  // node id or head block | kLeafBit
  float lo[3], hi[3];  // tight box of the cell's points
  std::uint32_t count;
};

struct HashEntry {
  std::int64_t key;  // packed cell coordinates, kEmpty = free
  std::uint32_t slot;
};

struct IncrementalIndex::Storage {
  HugePool<TreeNode, 15> nodes;
  HugePool<LeafBlock, 11> blocks;
  HugePool<std::uint32_t, 19> next_of;  // per block: the next block of its leaf (kNil at the end)
  HugePool<CellRec, 15> cells;
  MappedArray<HashEntry> table;
  MappedArray<Point3f> points;  // insertion order (points())
  std::vector<std::uint32_t> free_blocks;
  std::int32_t occ_lo[3] = {0, 0, 0}, occ_hi[3] = {0, 0, 0};  // box of the occupied cells
  float margin = 0;  // m, slack on cell faces for the rounding of floor(p / cell_size)
  std::uint32_t leaf_cap = kSlots;
  // Split scratch (add() is not thread-safe anyway).
  std::vector<float> sp;             // x, y, z interleaved
  std::vector<std::uint32_t> sid;    // indices
  std::vector<float> vals;

  std::uint32_t new_block() {
    LeafBlock b;
    std::fill(&b.c[0][0][0], &b.c[0][0][0] + 3 * kSlots, kInf);
    std::fill(std::begin(b.idx), std::end(b.idx), Neighbor::kNone);
    if (!free_blocks.empty()) {
      const std::uint32_t id = free_blocks.back();
      free_blocks.pop_back();
      blocks[id] = b;
      next_of[id] = kNil;
      return id;
    }
    if (blocks.size() >= kMaxBlocks)
      throw InvalidArgument("incremental: too many leaf blocks (" + std::to_string(kMaxBlocks) + ")");
    next_of.push(kNil);
    return blocks.push(b);
  }

  void rehash(std::size_t capacity) {
    table.assign(capacity, HashEntry{kEmpty, 0});
    const std::size_t mask = capacity - 1;
    for (std::uint32_t s = 0; s < cells.size(); ++s) {
      const std::int64_t key = pack(cells[s].c);
      std::size_t h = hash_of(key, mask);
      while (table[h].key != kEmpty) h = (h + 1) & mask;
      table[h] = HashEntry{key, s};
    }
  }

  std::uint32_t find(std::int64_t key) const {
    const std::size_t mask = table.size() - 1;
    for (std::size_t h = hash_of(key, mask);; h = (h + 1) & mask) {
      if (table[h].key == key) return table[h].slot;
      if (table[h].key == kEmpty) return Neighbor::kNone;
    }
  }

  // The table grows (doubles) when a new cell would fill it beyond half: one
  // rehash of the cells (not of the points) every doubling. Measured: sizing
  // it ahead for the whole batch's worst case (one new cell per point) made it
  // 4M entries (64 MB) for 36k cells after the 2M-point build, and every
  // query's probe a cache and TLB miss; compact, it stays in cache.
  std::uint32_t find_or_insert(const std::int32_t* c) {
    const std::int64_t key = pack(c);
    std::size_t mask = table.size() - 1;
    std::size_t h = hash_of(key, mask);
    for (; table[h].key != kEmpty; h = (h + 1) & mask)
      if (table[h].key == key) return table[h].slot;
    if (2 * (static_cast<std::size_t>(cells.size()) + 1) > table.size()) {
      rehash(2 * table.size());
      mask = table.size() - 1;
      for (h = hash_of(key, mask); table[h].key != kEmpty; h = (h + 1) & mask) {
      }
    }
    CellRec cell{};
    for (int d = 0; d < 3; ++d) cell.c[d] = c[d];
    cell.root = kNil;
    const std::uint32_t s = cells.push(cell);
    table[h] = HashEntry{key, s};
    if (s == 0) {
      for (int d = 0; d < 3; ++d) occ_lo[d] = occ_hi[d] = c[d];
    } else {
      for (int d = 0; d < 3; ++d) {
        occ_lo[d] = std::min(occ_lo[d], c[d]);
        occ_hi[d] = std::max(occ_hi[d], c[d]);
      }
    }
    return s;
  }

  static void append(LeafBlock& b, std::uint32_t slot, const float* p, std::uint32_t id) {
    for (int d = 0; d < 3; ++d) b.c[slot / kLane][d][slot % kLane] = p[d];
    b.idx[slot] = id;
  }

  // Writes scratch points [order...] into a new leaf chain; returns its head | kLeafBit.
  std::uint32_t write_leaf(const std::uint32_t* order, std::uint32_t n, float* lo, float* hi) {
    std::uint32_t head = kNil;
    std::uint32_t count = 0;
    for (int d = 0; d < 3; ++d) {
      lo[d] = kInf;
      hi[d] = -kInf;
    }
    for (std::uint32_t k = 0; k < n; ++k) {
      if (head == kNil || count == leaf_cap) {
        const std::uint32_t b = new_block();
        next_of[b] = head;
        head = b;
        count = 0;
      }
      const float* p = &sp[3 * static_cast<std::size_t>(order[k])];
      append(blocks[head], count++, p, sid[order[k]]);
      for (int d = 0; d < 3; ++d) {
        lo[d] = std::min(lo[d], p[d]);
        hi[d] = std::max(hi[d], p[d]);
      }
    }
    return leaf_ref(head, count, next_of[head] != kNil);
  }

  // Builds the subtree over scratch points order[0, n) inside `region`; returns
  // its reference (kNil when empty) and the points' tight box in lo/hi.
  // Splits are at the region's midpoint along the widest side of the points'
  // box (a bintree: positions fixed by geometry, not by the data). Measured:
  // median splits of the leaf's points (the first version) degenerate into
  // vines when a scan line sweeps through a cell (every split peels off one
  // leaf at the end: depth 45 on the benchmark's map).
  std::uint32_t build(std::uint32_t* order, std::uint32_t n, float* rlo, float* rhi, float* lo, float* hi) {
    for (int d = 0; d < 3; ++d) {
      lo[d] = kInf;
      hi[d] = -kInf;
    }
    if (n == 0) return kNil;
    for (std::uint32_t k = 0; k < n; ++k)
      for (int d = 0; d < 3; ++d) {
        lo[d] = std::min(lo[d], sp[3 * order[k] + d]);
        hi[d] = std::max(hi[d], sp[3 * order[k] + d]);
      }
    std::uint32_t dim = 0;
    for (std::uint32_t e = 1; e < 3; ++e)
      if (hi[e] - lo[e] > hi[dim] - lo[dim]) dim = e;
    if (n <= leaf_cap || !(hi[dim] > lo[dim])) {  // small enough, or all points equal: one leaf (chain)
      float l[3], h[3];
      return write_leaf(order, n, l, h);
    }
    float s = 0.5F * (rlo[dim] + rhi[dim]);
    if (!(rhi[dim] - rlo[dim] >= hi[dim] - lo[dim]) || !(s > rlo[dim] && s < rhi[dim])) {
      // The points reach outside the region (floor() rounding at cell faces)
      // or the region is exhausted in floats: split at the median instead,
      // which always separates (both sides non-empty).
      vals.resize(n);
      for (std::uint32_t k = 0; k < n; ++k) vals[k] = sp[3 * order[k] + dim];
      std::nth_element(vals.begin(), vals.begin() + n / 2, vals.begin() + n);
      s = vals[n / 2];
      if (!(lo[dim] < s)) {
        s = kInf;
        for (std::uint32_t k = 0; k < n; ++k)
          if (vals[k] > lo[dim]) s = std::min(s, vals[k]);
      }
      rlo[dim] = std::min(rlo[dim], lo[dim]);
      rhi[dim] = std::max(rhi[dim], hi[dim]);
    }
    const auto mid = static_cast<std::uint32_t>(
        std::partition(order, order + n, [&](std::uint32_t k) { return sp[3 * k + dim] < s; }) - order);
    TreeNode node{};
    node.split = s;
    node.dim = dim;
    const float rmax = rhi[dim];
    rhi[dim] = s;
    node.child[0] = build(order, mid, rlo, rhi, node.lo[0], node.hi[0]);
    rhi[dim] = rmax;
    const float rmin = rlo[dim];
    rlo[dim] = s;
    node.child[1] = build(order + mid, n - mid, rlo, rhi, node.lo[1], node.hi[1]);
    rlo[dim] = rmin;
    return nodes.push(node);
  }

  // Replaces the full leaf *ref (inside `region`) by a subtree over its points and p.
  void split(std::uint32_t* ref, float* rlo, float* rhi, const float* p, std::uint32_t id) {
    sp.clear();
    sid.clear();
    std::uint32_t count = ref_count(*ref);
    for (std::uint32_t b = ref_block(*ref); b != kNil; count = leaf_cap) {
      const LeafBlock& blk = blocks[b];
      for (std::uint32_t k = 0; k < count; ++k) {
        sp.insert(sp.end(), {blk.x(k), blk.y(k), blk.z(k)});
        sid.push_back(blk.idx[k]);
      }
      free_blocks.push_back(b);
      b = next_of[b];
    }
    sp.insert(sp.end(), {p[0], p[1], p[2]});
    sid.push_back(id);
    const auto n = static_cast<std::uint32_t>(sid.size());
    scratch_order.resize(n);
    for (std::uint32_t k = 0; k < n; ++k) scratch_order[k] = k;
    float lo[3], hi[3];
    *ref = build(scratch_order.data(), n, rlo, rhi, lo, hi);
  }
  std::vector<std::uint32_t> scratch_order;

  void insert(std::uint32_t slot, const float* p, std::uint32_t id, float cell_size) {
    CellRec& cell = cells[slot];
    if (cell.count == 0) {
      for (int d = 0; d < 3; ++d) cell.lo[d] = cell.hi[d] = p[d];
      cell.root = leaf_ref(new_block(), 0, false);
    } else {
      for (int d = 0; d < 3; ++d) {
        cell.lo[d] = std::min(cell.lo[d], p[d]);
        cell.hi[d] = std::max(cell.hi[d], p[d]);
      }
    }
    ++cell.count;
    float rlo[3], rhi[3];  // the region of *ref: the cell's nominal box, halved on the way down
    for (int d = 0; d < 3; ++d) {
      rlo[d] = static_cast<float>(cell.c[d]) * cell_size;
      rhi[d] = static_cast<float>(cell.c[d] + 1) * cell_size;
    }
    std::uint32_t* ref = &cell.root;  // pages never move: the pointer stays valid while nodes are added
    const float* lo = cell.lo;
    const float* hi = cell.hi;
    while ((*ref & kLeafBit) == 0) {
      TreeNode& n = nodes[*ref];
      const int side = p[n.dim] < n.split ? 0 : 1;
      for (int d = 0; d < 3; ++d) {
        n.lo[side][d] = std::min(n.lo[side][d], p[d]);
        n.hi[side][d] = std::max(n.hi[side][d], p[d]);
      }
      (side == 0 ? rhi : rlo)[n.dim] = n.split;
      lo = n.lo[side];
      hi = n.hi[side];
      ref = &n.child[side];
    }
    if (*ref == kNil) {  // an empty half of a bintree split: its first point
      const std::uint32_t nb = new_block();
      append(blocks[nb], 0, p, id);
      *ref = leaf_ref(nb, 1, false);
      return;
    }
    const std::uint32_t head = ref_block(*ref);
    const std::uint32_t count = ref_count(*ref);
    if (count < leaf_cap) {
      append(blocks[head], count, p, id);
      *ref = leaf_ref(head, count + 1, ref_chained(*ref));
      return;
    }
    if (lo[0] == hi[0] && lo[1] == hi[1] && lo[2] == hi[2]) {
      // All points of this leaf are equal: no split separates them; chain a block.
      const std::uint32_t nb = new_block();
      next_of[nb] = head;
      append(blocks[nb], 0, p, id);
      *ref = leaf_ref(nb, 1, true);
      return;
    }
    split(ref, rlo, rhi, p, id);
  }
};

void IncrementalIndexParams::validate() const {
  require_in_range("incremental.cell_size", cell_size, 1e-4, 1e4);
  require_in_range("incremental.leaf_size", leaf_size, 1, 256);
}

IncrementalIndex::IncrementalIndex(IncrementalIndexParams params) : params_(params) {
  params_.validate();
  cell_ = static_cast<float>(params_.cell_size);
  inv_cell_ = static_cast<float>(1.0 / params_.cell_size);
  clear();
}

IncrementalIndex::~IncrementalIndex() = default;
IncrementalIndex::IncrementalIndex(IncrementalIndex&& o) noexcept
    : params_(o.params_), cell_(o.cell_), inv_cell_(o.inv_cell_), points_(o.points_), size_(o.size_),
      st_(std::move(o.st_)) {
  o.points_ = nullptr;
  o.size_ = 0;
}
IncrementalIndex& IncrementalIndex::operator=(IncrementalIndex&& o) noexcept {
  params_ = o.params_;
  cell_ = o.cell_;
  inv_cell_ = o.inv_cell_;
  points_ = std::exchange(o.points_, nullptr);
  size_ = std::exchange(o.size_, 0);
  st_ = std::move(o.st_);
  return *this;
}

void IncrementalIndex::clear() {
  st_ = std::make_unique<Storage>();
  points_ = nullptr;
  size_ = 0;
  st_->leaf_cap = static_cast<std::uint32_t>(std::min(params_.leaf_size, static_cast<int>(kSlots)));
  // At least two slots per leaf, so that a split always leaves room on both sides.
  st_->leaf_cap = std::max<std::uint32_t>(st_->leaf_cap, 2);
}

void IncrementalIndex::build(std::span<const Point3f> points) {
  detail::check_build_input("incremental", points);
  clear();
  add(points);
}

void IncrementalIndex::add(std::span<const Point3f> points) {
  if (points.empty()) return;
  if (size_ + points.size() >= Neighbor::kNone)
    throw InvalidArgument("incremental: too many points for 32-bit indices");
  const double limit = static_cast<double>(kCoordLimit - 1) * params_.cell_size;
  for (std::size_t i = 0; i < points.size(); ++i) {
    if (!points[i].allFinite())
      throw InvalidArgument("incremental: added point " + std::to_string(i) + " has a non-finite coordinate");
    if (points[i].cwiseAbs().maxCoeff() >= limit)
      throw InvalidArgument("incremental: added point " + std::to_string(i) + " is out of range: |coordinate| must be < " +
                            std::to_string(limit) + " m (2^20 cells of " + std::to_string(params_.cell_size) + " m)");
  }
  Storage& st = *st_;
  const auto base = static_cast<std::uint32_t>(size_);
  st.points.append(points.data(), points.size());
  points_ = st.points.data();
  size_ = st.points.size();
  if (st.table.size() == 0) st.rehash(1024);
  float max_abs = 0;
  for (std::size_t i = 0; i < points.size(); ++i) {
    const float p[3] = {points[i].x(), points[i].y(), points[i].z()};
    max_abs = std::max(max_abs, points[i].cwiseAbs().maxCoeff());
    std::int32_t c[3];
    for (int d = 0; d < 3; ++d) c[d] = static_cast<std::int32_t>(std::floor(p[d] * inv_cell_));
    st.insert(st.find_or_insert(c), p, base + static_cast<std::uint32_t>(i), cell_);
  }
  // floor(p / cell) is rounded: a point may sit a few ulps outside its cell's
  // nominal faces. Cell- and ring-level pruning is widened by this margin; the
  // boxes inside the cells are tight, computed from the points.
  st.margin = std::max(st.margin, 1e-3F * cell_ + 4e-6F * max_abs);
}

std::size_t IncrementalIndex::cell_count() const { return st_->cells.size(); }

std::size_t IncrementalIndex::max_cell_points() const {
  std::size_t m = 0;
  for (std::uint32_t s = 0; s < st_->cells.size(); ++s) m = std::max<std::size_t>(m, st_->cells[s].count);
  return m;
}

std::size_t IncrementalIndex::leaf_count() const {
  // Leaves, not blocks: a chain of blocks is one leaf.
  std::size_t leaves = 0;
  std::vector<std::uint32_t> stack;
  for (std::uint32_t s = 0; s < st_->cells.size(); ++s) {
    stack.push_back(st_->cells[s].root);
    while (!stack.empty()) {
      const std::uint32_t r = stack.back();
      stack.pop_back();
      if (r == kNil) continue;
      if ((r & kLeafBit) != 0) {
        ++leaves;
      } else {
        stack.push_back(st_->nodes[r].child[0]);
        stack.push_back(st_->nodes[r].child[1]);
      }
    }
  }
  return leaves;
}

std::size_t IncrementalIndex::depth() const {
  std::size_t deepest = 0;
  std::vector<std::pair<std::uint32_t, std::size_t>> stack;
  for (std::uint32_t s = 0; s < st_->cells.size(); ++s) {
    stack.emplace_back(st_->cells[s].root, 1);
    while (!stack.empty()) {
      const auto [r, dep] = stack.back();
      stack.pop_back();
      if (r == kNil) continue;
      deepest = std::max(deepest, dep);
      if ((r & kLeafBit) == 0) {
        stack.emplace_back(st_->nodes[r].child[0], dep + 1);
        stack.emplace_back(st_->nodes[r].child[1], dep + 1);
      }
    }
  }
  return deepest;
}

void IncrementalIndex::check(const Point3f& q) const {
  detail::check_query("incremental", st_->cells.size() > 0, q);
}

namespace {
// Branch-free 1-NN scan of a leaf chain: whole chunks of kLane slots (the
// unused slots are +inf), the branch only when a chunk improves the bound.
void scan_leaf_nn(const HugePool<LeafBlock, 11>& blocks, const HugePool<std::uint32_t, 19>& next_of, std::uint32_t ref,
                  std::uint32_t full, const float* q, float& best, std::uint32_t& best_id) {
  std::uint32_t count = ref_count(ref);
  for (std::uint32_t b = ref_block(ref);;) {
    const LeafBlock& blk = blocks[b];
    const std::uint32_t chunks = (count + kLane - 1) / kLane;
    for (std::uint32_t c = 0; c < chunks; ++c) {
      const float* xs = blk.c[c][0];
      const float* ys = blk.c[c][1];
      const float* zs = blk.c[c][2];
      float dd[kLane];
      for (std::uint32_t k = 0; k < kLane; ++k) dd[k] = squared_distance(q[0], q[1], q[2], xs[k], ys[k], zs[k]);
      float m = dd[0];
      for (std::uint32_t k = 1; k < kLane; ++k) m = std::min(m, dd[k]);
      if (m <= best) {
        std::uint32_t k = 0;
        while (dd[k] != m) ++k;
        best = m;
        best_id = blk.idx[c * kLane + k];
      }
    }
    if (!ref_chained(ref)) return;
    b = next_of[b];
    if (b == kNil) return;
    count = full;
  }
}

template <typename Collect>
void scan_leaf_collect(const HugePool<LeafBlock, 11>& blocks, const HugePool<std::uint32_t, 19>& next_of,
                       std::uint32_t ref, std::uint32_t full, const float* q, Collect& col) {
  std::uint32_t count = ref_count(ref);
  for (std::uint32_t b = ref_block(ref); b != kNil; count = full) {
    const LeafBlock& blk = blocks[b];
    for (std::uint32_t k = 0; k < count; ++k) {
      const float dd = squared_distance(q[0], q[1], q[2], blk.x(k), blk.y(k), blk.z(k));
      if (dd <= col.bound()) col.add(dd, blk.idx[k]);
    }
    b = next_of[b];
  }
}

// A cell's tree, nearer child first (by the children's tight boxes); a child
// only when its box is within the current bound. Iterates down the near side,
// recurses for the far side only when both are in reach.
template <typename Collect>
void search_tree(const HugePool<TreeNode, 15>& nodes, const HugePool<LeafBlock, 11>& blocks,
                 const HugePool<std::uint32_t, 19>& next_of, std::uint32_t full, std::uint32_t ref, const float* q,
                 Collect& col) {
  if (ref == kNil) return;  // an empty half
  while ((ref & kLeafBit) == 0) {
    const TreeNode& n = nodes[ref];
    const float d0 = box_d2(q, n.lo[0], n.hi[0]);
    const float d1 = box_d2(q, n.lo[1], n.hi[1]);
    const int near = (d1 < d0 || (d1 == d0 && !(q[n.dim] < n.split))) ? 1 : 0;
    const float dn = near != 0 ? d1 : d0;
    const float df = near != 0 ? d0 : d1;
    if (dn > col.bound()) return;
    if (df <= col.bound()) {
      search_tree(nodes, blocks, next_of, full, n.child[near], q, col);
      if (df > col.bound()) return;  // the bound may have shrunk
      ref = n.child[1 - near];
    } else {
      ref = n.child[near];
    }
    if (ref == kNil) return;
  }
  if constexpr (std::is_same_v<Collect, NearestCollector>) {
    scan_leaf_nn(blocks, next_of, ref, full, q, col.best, col.index);
  } else {
    scan_leaf_collect(blocks, next_of, ref, full, q, col);
  }
}
}  // namespace

// Ring walk (see the header). Collect has bound() (a squared distance) and is
// either the NearestCollector or a k-NN / radius collector with add().
template <typename Collect>
void IncrementalIndex::search(const float* q, Collect& col) const {
  const Storage& st = *st_;
  std::int32_t c[3];
  for (int d = 0; d < 3; ++d)
    c[d] = std::clamp(static_cast<std::int32_t>(std::max(std::min(std::floor(q[d] * inv_cell_), 2e9F), -2e9F)),
                      -kCoordLimit + 1, kCoordLimit - 1);
  std::int32_t kmax = 0;
  for (int d = 0; d < 3; ++d) kmax = std::max({kmax, c[d] - st.occ_lo[d], st.occ_hi[d] - c[d]});
  const float margin = st.margin;
  auto visit_cell = [&](const std::int32_t* cc) {
    float lo[3], hi[3];
    for (int d = 0; d < 3; ++d) {
      lo[d] = static_cast<float>(cc[d]) * cell_ - margin;
      hi[d] = static_cast<float>(cc[d] + 1) * cell_ + margin;
    }
    if (box_d2(q, lo, hi) > col.bound()) return;  // before the hash probe
    const std::uint32_t s = st.find(pack(cc));
    if (s == Neighbor::kNone) return;
    const CellRec& cell = st.cells[s];
    if (box_d2(q, cell.lo, cell.hi) > col.bound()) return;
    search_tree(st.nodes, st.blocks, st.next_of, st.leaf_cap, cell.root, q, col);
  };
  // The query's own cell first: it usually holds the answer, and the bound it
  // leaves decides which other cells are worth a probe.
  visit_cell(c);
  // Bounded queries: then only the cells that meet the (shrunk) bound's box.
  // Measured: the ring walk's per-cell tests were a quarter of the 1-NN time
  // on the benchmark's map and two thirds of the index's time in the mapper
  // (sparse map, ICP bounds of 0.25 m: 4^3 cells in the initial bound's box).
  // Exact: a point within the bound lies within sqrt(bound) of q per axis, and
  // floor(x / cell) is monotone in x; r is padded for the rounding of sqrt and
  // of the distance, and by the margin.
  const float b0 = col.bound();
  if (b0 < kInf) {
    const float r = std::sqrt(b0) * (1.0F + 1e-5F) + margin;
    std::int32_t blo[3], bhi[3];
    std::int64_t volume = 1;
    for (int d = 0; d < 3; ++d) {
      const float l = std::max(std::floor((q[d] - r) * inv_cell_), -2e9F);
      const float h = std::min(std::floor((q[d] + r) * inv_cell_), 2e9F);
      blo[d] = std::max(static_cast<std::int32_t>(l), st.occ_lo[d]);
      bhi[d] = std::min(static_cast<std::int32_t>(h), st.occ_hi[d]);
      if (blo[d] > bhi[d]) return;  // nothing occupied within the bound
      volume *= bhi[d] - blo[d] + 1;
    }
    if (volume <= 64) {
      std::int32_t cc[3];
      for (cc[0] = blo[0]; cc[0] <= bhi[0]; ++cc[0])
        for (cc[1] = blo[1]; cc[1] <= bhi[1]; ++cc[1])
          for (cc[2] = blo[2]; cc[2] <= bhi[2]; ++cc[2])
            if (cc[0] != c[0] || cc[1] != c[1] || cc[2] != c[2]) visit_cell(cc);
      return;
    }
  }
  for (std::int32_t k = 1; k <= kmax; ++k) {  // ring 0 (the own cell) is done
    {
      // Points of ring k are at least this far: q to the faces of the block of rings < k.
      float lb = kInf;
      for (int d = 0; d < 3; ++d) {
        lb = std::min(lb, q[d] - static_cast<float>(c[d] - k + 1) * cell_);
        lb = std::min(lb, static_cast<float>(c[d] + k) * cell_ - q[d]);
      }
      lb -= margin;
      if (lb > 0 && lb * lb > col.bound()) break;
    }
    std::int32_t lo[3], hi[3];
    for (int d = 0; d < 3; ++d) {
      lo[d] = std::max(c[d] - k, st.occ_lo[d]);
      hi[d] = std::min(c[d] + k, st.occ_hi[d]);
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
  if (k >= size_) {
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
  knn(query, max_results == 0 ? size_ : max_results, r, out);
}

void IncrementalIndex::run_batch(std::span<const Point3f> queries, const std::uint32_t* hints, float max_dist,
                                 std::span<Neighbor> out, int threads) const {
  detail::check_batch(queries.size(), out.size(), threads);
  detail::check_distance("incremental", "max_dist", max_dist);
  if (st_->cells.size() == 0) throw std::logic_error("incremental: query before build()");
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
      // A candidate's distance is an exact starting bound (the cached kd-tree
      // idea, Nuechter et al. 2007): the hint, then the previous answer.
      auto offer = [&](std::uint32_t cand) {
        if (cand == Neighbor::kNone || cand >= size_) return;
        const float d = squared_distance(queries[i], points_[cand]);
        if (d <= col.best) {
          col.best = d;
          col.index = cand;
        }
      };
      if (hints != nullptr) offer(hints[i]);
      if (params_.chain_hints) offer(prev);
      search(q, col);
      out[i] = col.index == Neighbor::kNone ? Neighbor{} : Neighbor{col.index, col.best};
      if (out[i].found()) prev = out[i].index;
    }
  };
  for_each_block(threads, (n + kBatchBlock - 1) / kBatchBlock, run_block);
}

void IncrementalIndex::nearest_batch(std::span<const Point3f> queries, float max_dist, std::span<Neighbor> out,
                                     int threads) const {
  run_batch(queries, nullptr, max_dist, out, threads);
}

void IncrementalIndex::nearest_batch_hinted(std::span<const Point3f> queries, std::span<const std::uint32_t> hints,
                                            float max_dist, std::span<Neighbor> out, int threads) const {
  detail::check_hints("incremental", hints.size(), queries.size());
  run_batch(queries, hints.data(), max_dist, out, threads);
}

}  // namespace rescuemap
