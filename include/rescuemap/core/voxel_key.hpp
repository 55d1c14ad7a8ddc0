#pragma once
// Integer cells of a cubic grid, one 64-bit key per cell and one hash of that
// key: the voxel filter, the sparse point map and the incremental search index
// all cut space into cells and look cells up in hash tables.

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>

namespace rescuemap {

// The cell of coordinate v in a grid of cells of edge 1 / inv_size:
// floor(v * inv_size), saturated to ±2^62 so that no finite input converts out
// of int64's range (undefined behaviour). v must not be NaN.
inline std::int64_t voxel_coord(double v, double inv_size) {
  constexpr double kMax = 4611686018427387904.0;  // 2^62
  return static_cast<std::int64_t>(std::clamp(std::floor(v * inv_size), -kMax, kMax));
}

// Cell coordinates in (-kVoxelPackLimit, kVoxelPackLimit) pack exactly into one
// key: 21 bits per axis (x in bits 0-20, y in 21-41, z in 42-62, each offset by
// 2^20), so bit 63 is always clear. That is ±104 km at 0.1 m cells, ±10 km at
// 1 cm. Outside, the packing wraps modulo 2^21 per axis and far cells share a
// key: a caller either refuses such cells (voxel_packable) or checks every
// candidate's true distance (the sparse map), or keys on the coordinates.
inline constexpr std::int64_t kVoxelPackLimit = std::int64_t{1} << 20;

inline bool voxel_packable(std::int64_t x, std::int64_t y, std::int64_t z) {
  auto in = [](std::int64_t c) { return c > -kVoxelPackLimit && c < kVoxelPackLimit; };
  return in(x) && in(y) && in(z);
}

inline std::uint64_t pack_voxel(std::int64_t x, std::int64_t y, std::int64_t z) {
  auto c = [](std::int64_t v) { return static_cast<std::uint64_t>(v + kVoxelPackLimit) & 0x1FFFFFull; };
  return c(x) | (c(y) << 21) | (c(z) << 42);
}

// A 64-bit hash whose every output bit depends on every input bit (the
// splitmix64 finaliser, Steele et al. 2014), so a table may take any bits of it
// as the slot: the low bits for a power-of-two table, the high ones for a
// filter. A Fibonacci product alone (key * 2^64/phi) does not do that: its bit
// k depends on the key's bits 0..k only, so taking bits 32+ of it for a table
// of 2^10 slots ignores x or z (whichever is packed high) entirely, and all the
// cells of a column share one home slot (tests/core/test_voxel_key.cpp).
inline std::uint64_t mix_hash(std::uint64_t key) {
  key ^= key >> 30;
  key *= 0xbf58476d1ce4e5b9ull;
  key ^= key >> 27;
  key *= 0x94d049bb133111ebull;
  key ^= key >> 31;
  return key;
}

// Cell coordinates, for tables keyed on the coordinates themselves (never aliased).
struct VoxelCoord {
  std::int64_t x = 0, y = 0, z = 0;
  friend bool operator==(const VoxelCoord&, const VoxelCoord&) = default;
};
struct VoxelCoordHash {
  // Cells farther apart than the pack range share a hash (never a table entry:
  // the table compares the coordinates), which only costs probes for maps
  // spanning more than ±2^20 cells.
  std::size_t operator()(const VoxelCoord& c) const {
    return static_cast<std::size_t>(mix_hash(pack_voxel(c.x, c.y, c.z)));
  }
};

}  // namespace rescuemap
