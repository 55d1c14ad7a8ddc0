#pragma once
// Map quality without ground truth: how crisp is the map that a set of scans
// and their poses produce? Two figures, both computed from one radius search
// per sampled map point (lower is better for both):
//
//  * Mean map entropy (MME): for every map point q_k the differential entropy of
//    the Gaussian fitted to the map points within `radius` of it,
//      h(q_k) = 0.5 · ln det(2πe · Σ(q_k)),   MME = 1/Q · Σ_k h(q_k)
//    (Droeschel, Stückler, Behnke, "Local multi-resolution representation for 6D
//    motion estimation and mapping with a continuously rotating 3D laser
//    scanner", ICRA 2014; Razlaw et al., "Evaluation of registration methods for
//    sparse 3D laser scans", ECMR 2015). Misaligned scans blur surfaces, which
//    inflates Σ and raises the entropy. Units: nats (ln of metres³).
//
//  * Point-to-plane residual: for every point of scan i, the distance to the
//    plane fitted (PCA) to the points of the OTHER scans within `radius`; the
//    median per scan, and the median over all points. Metres. Scans that do not
//    overlap any other scan contribute no residuals.
//
// Σ = 1/n Σ_j (p_j − μ)(p_j − μ)ᵀ over the n neighbours (the query included).
// Neighbourhoods with fewer than min_neighbors points, or a singular Σ (det <= 0,
// e.g. a noise-free plane with noise_floor = 0), are skipped and counted.

#include <cstddef>
#include <limits>
#include <span>
#include <vector>

#include "rescuemap/core/point_cloud.hpp"
#include "rescuemap/core/transform.hpp"

namespace rescuemap {

struct MapQualityParams {
  double radius = 0.3;          // m, neighbourhood radius (Razlaw et al. use 0.3 m), (0, 100]
  int min_neighbors = 5;        // smallest neighbourhood used (query included), [3, 1e6]
  double noise_floor = 0.0;     // m, σ added on each axis of Σ for the entropy (0 = the paper's MME), [0, 1]
  int sample_step = 1;          // evaluate every k-th map point (1 = all), [1, 1e6]
  bool entropy = true;          // compute MME
  bool plane_residual = true;   // compute the point-to-plane residuals
  int threads = 1;              // explicit; the result does not depend on it, [1, 1024]

  // Throws InvalidArgument naming the field and its allowed range.
  void validate() const;
};

struct MapQualityResult {
  static constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

  std::size_t map_points = 0;         // all points of all scans
  std::size_t queries = 0;            // points evaluated (map_points / sample_step)

  double mean_map_entropy = kNaN;     // nats, NaN if no neighbourhood qualified
  std::size_t entropy_points = 0;     // queries that contributed to the MME
  std::size_t entropy_skipped = 0;    // too few neighbours or singular Σ

  double plane_residual_median = kNaN;        // m, median over all residuals
  double plane_residual_mean_of_medians = kNaN;  // m, mean over scans of the per-scan medians
  std::vector<double> scan_plane_median;      // m, per scan; NaN where the scan has no residual
  std::vector<std::size_t> scan_plane_points; // residuals per scan
  std::size_t plane_points = 0;               // queries that produced a residual
  std::size_t plane_skipped = 0;              // too few other-scan neighbours
};

// `scans[i]` are the points of scan i in its own frame, `poses[i]` = T_map_scan_i.
// Throws InvalidArgument for mismatched sizes, no points at all, non-finite
// points, or out-of-range params.
MapQualityResult map_quality(std::span<const std::span<const Point3f>> scans, std::span<const Transform> poses,
                             const MapQualityParams& params);
MapQualityResult map_quality(std::span<const PointCloud> scans, std::span<const Transform> poses,
                             const MapQualityParams& params);

}  // namespace rescuemap
