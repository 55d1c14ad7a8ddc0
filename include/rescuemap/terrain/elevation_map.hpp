#pragma once
// A 2.5D elevation map: a horizontal grid over the map frame's x-y plane, one
// height per cell, updated point by point as scans arrive (robot-centric
// elevation mapping, Fankhauser et al., "Robot-centric elevation mapping with
// uncertainty estimates", CLAWAR 2014; "Probabilistic terrain mapping for
// mobile robots with uncertain localization", RA-L 2018), with overhangs
// handled as multi-level surface maps do (Triebel, Pfaff & Burgard,
// "Multi-level surface maps for outdoor terrain mapping and loop closing",
// IROS 2006): each cell keeps a few vertical patches, i.e. intervals of
// heights with points, separated by empty gaps at least `overhang_gap` high.
// The reachable ground of a cell is its LOWEST patch: a table top, a ceiling
// or an upper floor high enough for the robot to pass under is a separate
// patch above it and does not hide the floor (Triebel's vertical-gap test;
// unlike Fankhauser's single-height map, which keeps the highest point).
//
// The height of a patch is the mean of its points in the top `surface_band`
// of the patch (what the robot stands on: the top of a step, not its face),
// so range noise averages out on flat ground instead of biasing the maximum
// upwards. Each patch also keeps its bottom layer (the points within the band
// of its lowest). Where a patch of many points has a thin top (fewer than
// `min_top_points` or `min_layer_share` of its points) over a well-populated
// bottom, the points above the floor are stray returns, or the tail of a face
// in a neighbouring cell strewn into this one by range noise (a neighbour with
// `leak_ratio` times as many points above its floor): then the patch's densest
// layer (HeightHistogram) is the surface: the floor, or a box top whose own floor
// is hidden. Where no layer below the top holds a share, the points stand up a
// face in the cell, an obstacle as high as its top (ElevationMap::surface_height).
// Per patch: min, max, mean, count and variance of all its points.

#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <optional>
#include <span>
#include <unordered_map>
#include <vector>

#include <Eigen/Core>

#include "rescuemap/core/point_cloud.hpp"

namespace rescuemap {

struct ElevationMapParams {
  double cell_size = 0.05;        // m, side of a grid cell, [0.005, 10]
  double overhang_gap = 0.50;     // m, empty height that separates two surfaces in a cell (the robot's height), [0.02, 20]
  double surface_band = 0.04;     // m, thickness of the top layer whose mean is the height, [0, 5]
  double min_range = 0.0;         // m, points nearer the sensor origin are ignored, [0, 1000]
  double max_range = 0.0;         // m, points farther are ignored (0 = no limit), [0, 1e5]
  double max_above_sensor = 0.0;  // m, points higher above the sensor origin are ignored (0 = no limit), [0, 1000]
  int min_top_points = 3;         // a layer (top or bottom) needs this many points to be a surface, [1, 1000]
  double min_layer_share = 0.25;  // ... and this share of its patch's points, once the patch has 4·min_top_points, [0, 1]
  double leak_ratio = 3.0;        // a neighbour with this many times the points above its floor holds the face, [1, 1000]
  // deg, a return counts towards its patch's surface histogram only when its beam came down at least this
  // steeply: a horizontal surface is seen from above, and a wall's dense band at the sensor's height (its
  // near-horizontal beams) is no surface, [0, 90]; scans inserted without a sensor origin count every point
  double surface_min_incidence_deg = 2.0;
  // m, free-space ceilings for unseen drops: the last ceiling_walk metres (horizontally) of every
  // downward beam, up to ceiling_margin before its return, passed through empty space, so the surface
  // of each cell under them lies below the beam; a cell keeps the lowest such height (ElevationGrid::
  // ceiling). Where no return came from a cell (a pit's inside, the floor beside a ramp's top) that is
  // the only bound on its height there is, and the traversability turns it into a drop (the occlusion
  // reasoning of Heckman, Lalonde, Vandapel & Hebert, "Potential negative obstacle detection by
  // occlusion labeling", IROS 2007). 0 = off, [0, 100]
  double ceiling_walk = 1.0;
  double ceiling_margin = 0.1;    // m along the beam before its return, not carved (range noise), [0, 10]
  int max_patches = 4;            // patches kept per cell (the two nearest merge beyond), [1, 4]
  double max_extent = 1e4;        // m, |x|, |y| beyond this are refused (a grid index must fit), [1, 1e6]

  // Throws InvalidArgument naming the field and its allowed range.
  void validate() const;
};

// A small histogram of a patch's heights: kBins bins of a width that doubles as
// the patch grows (base · 2^level, on a lattice of that width, so two histograms
// merge exactly), each with its point count and height sum. It finds the densest
// surface-band-wide layer of the patch (its mode), the surface under a tail of
// face returns or stray points above it, which the incremental top and bottom
// layers cannot see when the floor of the cell is hidden under a box top or the
// points below it are as thin as those above (docs/terrain.md, "layer rule").
struct HeightHistogram {
  static constexpr int kBins = 16;
  std::array<std::uint32_t, kBins> count{};
  std::array<float, kBins> sum{};
  std::int32_t offset = 0;  // lattice index of bin 0
  std::uint8_t level = 0;   // bin width = base · 2^level
  std::uint32_t total = 0;

  // base: the finest bin width (m, > 0).
  void add(float z, double base);
  void merge(const HeightHistogram& other);
  double width(double base) const { return std::ldexp(base, level); }
  struct Layer {
    std::uint32_t count = 0;
    double mean = 0.0;          // m, of the layer's points
  };
  // The window of `band` height and one bin more (a layer straddles a bin edge as
  // often as not; at least two bins) holding the most points, ties to the higher;
  // with peak_ratio > 0 only among the windows holding at least peak_ratio times as
  // many points as each window of the same height just above and just below them
  // (a surface is a peak of the height profile; a face's rows are a plateau). No such
  // window, or an empty histogram: count 0.
  Layer densest(double band, double base, double peak_ratio = 0.0) const;

 private:
  void regrid(std::uint8_t new_level, std::int32_t new_offset);
  // Lattice indices of the lowest and highest occupied bins at `at_level` (>= level); not empty.
  void occupied(std::uint8_t at_level, std::int64_t& lo, std::int64_t& hi) const;
};

// The points within a band of a patch's highest point (the top layer, sign +1) or of
// its lowest (the bottom layer, sign −1), exact to a quarter band: kSub sub-bins of
// q = band/4 on a lattice, sliding with the extreme point. (An incremental sum of the
// points near the top when they arrived kept every point of a face scanned bottom-up:
// each new point raised the top by less than the band, and the layer became the face.)
struct EdgeLayer {
  static constexpr int kSub = 5;  // the band and the sub-bin the extreme point is in
  std::array<std::uint32_t, kSub> count{};
  std::array<float, kSub> sum{};
  std::int32_t edge = 0;  // lattice index of the extreme point's sub-bin; sub-bin k is edge − sign·k
  bool empty = true;

  void add(float z, double q, int sign);
  void merge(const EdgeLayer& other, int sign);
  std::uint32_t points() const;
  double mean() const;  // NaN when empty

 private:
  void slide(std::int64_t m);  // every sub-bin m deeper; those beyond the band drop out
};

// One vertical interval of a cell with points in it.
struct SurfacePatch {
  // float: heights are metres near the robot, 7 significant digits are plenty,
  // and a cell stays small (the map holds one per 5 cm square).
  float lo = 0.0f, hi = 0.0f;  // m, lowest and highest point
  float mean = 0.0f;           // of all points (Welford's running mean)
  float m2 = 0.0f;             // sum of squared deviations from the mean (Welford)
  std::uint32_t count = 0;
  EdgeLayer top;               // the points within surface_band of hi (to a quarter band)
  EdgeLayer bottom;            // the points within surface_band of lo
  HeightHistogram histogram;   // of its points that may lie on a horizontal surface (steep enough beams)
  std::uint32_t top_count() const { return top.points(); }
  std::uint32_t base_count() const { return bottom.points(); }
  std::uint32_t raised_points() const { return count - std::min(count, base_count()); }  // above the bottom layer
  double height() const { return top.empty ? hi : top.mean(); }            // the top layer's mean
  double base_height() const { return bottom.empty ? lo : bottom.mean(); }  // the bottom layer's
  double variance() const { return count > 1 ? static_cast<double>(m2) / (count - 1) : 0.0; }
};

struct ElevationCell {
  // Sorted by height, the first `used` valid. On the heap and grown as patches appear:
  // a patch is 256 bytes (its histogram and layers) and most cells hold one.
  std::vector<SurfacePatch> patches;
  std::uint8_t used = 0;
  // Holds fill points only (ElevationMap::insert_fill: the ground a robot stood on, which no
  // scan saw): the first point a scan puts here replaces them.
  bool filled = false;
  const SurfacePatch& ground() const { return patches[0]; }
};

// A dense snapshot of the map over its bounding cells, for traversability and files.
// Cell (i, j) covers x in [x0 + i·c, x0 + (i+1)·c), y in [y0 + j·c, y0 + (j+1)·c);
// stored row-major with j (y) outer: index j·nx + i. Unknown cells have count 0
// and NaN heights.
struct ElevationGrid {
  double cell_size = 0.05;
  double x0 = 0.0, y0 = 0.0;  // m, corner of cell (0, 0) in the map frame
  int nx = 0, ny = 0;
  std::vector<float> height;    // m, the ground patch's surface height (NaN: unknown)
  std::vector<float> min, max, mean, variance;  // m, m², of the ground patch
  std::vector<std::uint32_t> count;             // points in the ground patch
  std::vector<std::uint8_t> levels;             // patches in the cell (overhangs above the ground: levels − 1)
  // m, the lowest height a beam passed over the cell at (ElevationMapParams::ceiling_walk): its surface
  // lies below; NaN where none did. Known or not: for unknown cells it is the only bound on the height.
  std::vector<float> ceiling;

  std::size_t size() const { return static_cast<std::size_t>(nx) * static_cast<std::size_t>(ny); }
  std::size_t index(int i, int j) const { return static_cast<std::size_t>(j) * static_cast<std::size_t>(nx) + static_cast<std::size_t>(i); }
  bool known(std::size_t k) const { return count[k] > 0; }
  std::size_t known_cells() const;
  Eigen::Vector2d center(int i, int j) const { return {x0 + (i + 0.5) * cell_size, y0 + (j + 0.5) * cell_size}; }
  // An all-unknown grid of nx × ny cells.
  static ElevationGrid unknown(double cell_size, double x0, double y0, int nx, int ny);
};

struct InsertStats {
  std::size_t inserted = 0;  // points that went into a cell
  std::size_t skipped = 0;   // out of range, above the sensor limit, or not finite
  // Inserted with a sensor origin and came down onto their cell at least
  // surface_min_incidence_deg: the returns the height histogram counts. Near none of a
  // scan's returns doing so means the origin is not where the sensor was (a frame on
  // the ground, as in 3DTK's hannover1 scans): the terrain command warns.
  std::size_t came_down = 0;
};

class ElevationMap {
 public:
  explicit ElevationMap(ElevationMapParams params = {});  // validates

  // Inserts a scan's points, given in the map frame, measured from sensor_origin
  // (map frame; the range and above-sensor limits and the ceilings' beams use it).
  // Incremental: cost is linear in the points, independent of the map's size.
  // Non-finite points are skipped.
  InsertStats insert(std::span<const Point3f> points_map, const Eigen::Vector3d& sensor_origin);
  // A whole map without sensor origins (no range or above-sensor limits, no ceilings).
  InsertStats insert(std::span<const Point3f> points_map);
  // Points inferred, not measured (fill_stand_footprints): each goes into a cell that holds no
  // scan's point, and the cell is marked filled; points for cells a scan saw are skipped.
  // A scan's point inserted later replaces a filled cell's points, so a map filled between
  // scans (serve's live layer) ends as one filled after all of them (the terrain command).
  InsertStats insert_fill(std::span<const Point3f> points_map);

  std::size_t cells() const { return cells_.size(); }
  const ElevationMapParams& params() const { return params_; }
  // The cell holding (x, y), or nullptr when nothing fell there.
  const ElevationCell* cell_at(double x, double y) const;
  // m, the free-space ceiling over the cell holding (x, y) (ElevationGrid::ceiling); NaN when no beam passed.
  double ceiling_at(double x, double y) const;

  // Dense snapshot over the bounding cells of everything inserted, plus `pad`
  // unknown cells around it. An empty map gives a 1 × 1 unknown grid at the origin.
  ElevationGrid grid(int pad = 0) const;
  // Dense snapshot over a fixed window (cells outside the map are unknown).
  ElevationGrid grid(double x0, double y0, int nx, int ny) const;

 private:
  bool within_extent(const Eigen::Vector3d& p) const;  // finite, |x|, |y| within max_extent
  // The cell holding (x, y), nullopt when (x, y) is not finite or beyond max_extent.
  std::optional<std::array<std::int32_t, 2>> cell_index(double x, double y) const;
  void grow_bounds(std::int32_t ix, std::int32_t iy);   // the bounding cells of everything inserted
  // surface_return: the point may lie on a horizontal surface (ElevationMapParams::surface_min_incidence_deg).
  void add_point(ElevationCell& cell, float z, bool surface_return);
  // The height the ground patch of cell (ix, iy) stands for (the rule: file comment);
  // NaN when its points are only the tail of a neighbour's face (the cell is unknown).
  double surface_height(std::int32_t ix, std::int32_t iy) const;
  // Calls f(ground patch) for each of the 8 neighbours of cell (ix, iy) that holds points.
  template <typename F>
  void for_each_neighbour(std::int32_t ix, std::int32_t iy, F&& f) const;
  // Ceilings live in tiles of kCeilingTile² cells: a beam walks through neighbouring cells, and
  // one hash lookup per tile instead of per cell keeps the walk a few ns per cell. Small tiles
  // (256 bytes) bound the memory a scattered cloud costs: a 1 m tail touches 2-4 of them, about
  // what its point's own cell costs.
  static constexpr int kCeilingTile = 8;
  struct CeilingTile {
    std::array<float, kCeilingTile * kCeilingTile> z;
  };
  struct CeilingCursor {  // the tile the walk is in
    std::uint64_t key = 0;
    CeilingTile* tile = nullptr;  // none yet
  };
  // Lowers the ceilings under the tail of the beam origin -> p (ElevationMapParams::ceiling_walk).
  void carve_ceiling(const Eigen::Vector3d& origin, const Eigen::Vector3d& p, CeilingCursor& cursor);
  float ceiling_cell(std::int64_t ix, std::int64_t iy) const;  // NaN when none
  ElevationMapParams params_;
  std::unordered_map<std::uint64_t, ElevationCell> cells_;
  std::unordered_map<std::uint64_t, CeilingTile> ceilings_;
  std::int32_t ix_min_ = std::numeric_limits<std::int32_t>::max(), ix_max_ = std::numeric_limits<std::int32_t>::min();
  std::int32_t iy_min_ = std::numeric_limits<std::int32_t>::max(), iy_max_ = std::numeric_limits<std::int32_t>::min();
};

}  // namespace rescuemap
