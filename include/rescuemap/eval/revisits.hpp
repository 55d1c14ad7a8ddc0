#pragma once
// Global consistency without ground truth: how well do two scans that see the
// same place agree, when they were taken far apart in time (a revisit)? A map
// that "doubles" where the robot comes back shows it here first; the sequential
// (consecutive-scan) figure shows local accuracy with the same measure.
//
// For a pair (i, j): the points of scan j (own frame) with range in
// [min_range, max_range], every sample_step-th of them, are moved into the map
// with T_map_j; for each, the nearest point of scan i (same range filter, all of
// them, moved with T_map_i) is found within max_dist. The pair's figures:
//   median   = median of the distances that were found (under max_dist), m
//   share    = (queries with a partner within good_dist) / queries
//   broken   = median > broken_median or share < broken_share
// Over a list of pairs: the mean of the medians, the mean share and the number
// of broken pairs. The defaults are those under which the hannover1 reference
// figures in ../shared/data were computed (median distances under 2 m, ranges
// 0.5–30 m, every 4th point; broken: median > 0.3 m or < 20 % within 0.2 m).
//
// Revisit pairs come from a list (i j per line) or are found in a reference
// trajectory: for every scan j, the nearest earlier scan i with j − i >= min_gap
// and ‖t_i − t_j‖ <= radius.

#include <cstddef>
#include <limits>
#include <span>
#include <utility>
#include <vector>

#include "rescuemap/core/point_cloud.hpp"
#include "rescuemap/core/transform.hpp"

namespace rescuemap {

struct RevisitParams {
  double min_range = 0.5;      // m, scan-frame range filter [0, 1e4]
  double max_range = 30.0;     // m, (min_range, 1e4]
  int sample_step = 4;         // every k-th query point of scan j [1, 1e6]
  double max_dist = 2.0;       // m, distances beyond do not enter the median (0, 1e4]
  double good_dist = 0.2;      // m, a query within this of scan i counts for the share (0, max_dist]
  double broken_median = 0.3;  // m, a pair with a larger median is broken (0, 1e4]
  double broken_share = 0.2;   // a pair with a smaller share is broken [0, 1]
  int threads = 1;             // [1, 1024]; the result does not depend on it
  void validate() const;       // throws InvalidArgument naming the field and its range
};

struct PairConsistency {
  int i = 0, j = 0;            // scan indices into the clouds/poses given
  std::size_t queries = 0;     // sampled points of scan j after the range filter
  std::size_t matched = 0;     // of them with a partner within max_dist
  double median = std::numeric_limits<double>::quiet_NaN();  // m; NaN when nothing matched
  double share = 0.0;          // within good_dist / queries
  bool broken = true;
};

struct ConsistencyResult {
  std::vector<PairConsistency> pairs;
  double mean_median = std::numeric_limits<double>::quiet_NaN();  // m, over pairs with a median
  double mean_share = 0.0;
  int broken = 0;
};

// clouds[k] in scan k's own frame, poses[k] = T_map_scan of scan k.
ConsistencyResult pair_consistency(std::span<const PointCloud> clouds, std::span<const Transform> poses,
                                   std::span<const std::pair<int, int>> pairs, const RevisitParams& params);

// Pairs (j − 1, j) for every scan j >= 1: the consecutive-scan figure.
std::vector<std::pair<int, int>> consecutive_pairs(std::size_t scans);

// Revisits in a reference trajectory: for every j the nearest earlier i with
// j − i >= min_gap and position distance <= radius (m); sorted by j.
std::vector<std::pair<int, int>> revisit_pairs_from_trajectory(std::span<const Transform> poses, int min_gap,
                                                               double radius);

// Per-segment drift against a reference: for every start a (step `segment`), the
// relative motion over `segment` scans compared with the reference's:
// E = (T_ref_a⁻¹ T_ref_b)⁻¹ (T_est_a⁻¹ T_est_b), b = a + segment.
struct SegmentDrift {
  int from = 0, to = 0;
  double path_m = 0.0;          // reference path length along the segment
  double translation_m = 0.0;   // ‖t_E‖
  double rotation_deg = 0.0;    // angle of R_E
  double percent = 0.0;         // 100 · translation / path (0 when the path is 0)
};
std::vector<SegmentDrift> segment_drift(std::span<const Transform> estimate, std::span<const Transform> reference,
                                        int segment);

}  // namespace rescuemap
