#pragma once
// Online loop closing for the mapper (issue: globally consistent maps of long
// runs). After each scan j is registered, the LoopCloser
//
//  1. propagates the pose uncertainty along the sequential edge
//     (pose_uncertainty.hpp), so the search radius grows with the drift since the
//     last closed loop: r_j = clamp(sigma_factor · √trace Σ_pos, min_radius, max_radius);
//  2. proposes candidates: earlier scans i (j − i >= min_gap, or j − i >=
//     min_excursion_gap when some scan between them lies beyond r_j from j) whose position lies
//     within r_j, nearest first, and the best Scan Context match (scan_context.hpp,
//     Kim & Kim 2018) among all earlier scans with j − i >= min_gap, which also finds
//     revisits beyond r_j;
//  3. verifies each by coarse-to-fine ICP of scan j against a submap of scans
//     i − w … i + w (in i's frame, current poses), from the relative pose of the
//     current poses (position candidates) or from the descriptor's yaw at i's
//     position (descriptor candidates); accepted only with an inlier share of
//     at least min_overlap at the final distance, then (refine) registered once more
//     with the mapper's minimiser down to its final distance. While the run follows an old
//     path whose loop edges agree (the previous scan got one), only the nearest
//     position candidate is verified;
//  4. checks consistency: a verified edge that agrees with the current poses
//     (within agree_m / agree_deg) is taken at once (it refines, it does not
//     correct); one that implies a correction stays pending until a second
//     verified edge from a scan within confirm_window agrees with it around the
//     cycle  T_i1_j1 · T_j1_j2 · T_i2_j2⁻¹ · T_i2_i1 ≈ I  (the short chains
//     j1 → j2 and i2 → i1 from the current poses; the pairwise-consistency idea
//     of Olson 2009, "Recognizing places using spectrally clustered local matches",
//     reduced to pairs). Unconfirmed edges expire; every refusal is logged.
//
// The mapper then distributes the error (elch.hpp), relaxes the pose graph
// (pose_graph.hpp) and rebuilds the map from the corrected poses.

#include <cstddef>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "rescuemap/core/point_cloud.hpp"
#include "rescuemap/core/transform.hpp"
#include "rescuemap/icp/icp_params.hpp"
#include "rescuemap/mapping/pose_uncertainty.hpp"
#include "rescuemap/mapping/scan_context.hpp"
#include "rescuemap/search/factory.hpp"

namespace rescuemap {

struct LoopClosureParams {
  bool enabled = true;             // search for loops while mapping
  // The search and verification for scan j run on a second thread while the mapper
  // takes scan j + 1 (reads, reduces, registers and merges it); their edges, and a
  // correction when a loop closes, are applied right after that merge. The order is
  // fixed, so the result does not depend on timing (it differs from false's, where
  // they are applied before scan j + 1 is registered). Mapper::finish() waits;
  // Mapper::settle_loop_detection() applies the last scan's at once (a paced session
  // does so when no scan is waiting). false: all of it inside add_scan(j).
  bool async = true;
  int min_gap = 30;                // scans between i and j at least [1, 1e6] ...
  // ... or, with `excursion`, fewer when the run left the search radius of j between
  // i and j (a loop shorter than min_gap scans, e.g. laps of a small arena), but at
  // least min_excursion_gap scans.
  bool excursion = true;
  int min_excursion_gap = 10;      // [1, 1e6]
  double min_radius = 4.0;         // m, search radius right after a closed loop [0, 1e4]
  double max_radius = 30.0;        // m, largest search radius [min_radius, 1e4]
  double sigma_factor = 3.0;       // radius = factor · position σ [0, 100]
  int max_candidates = 2;          // position candidates verified per scan, nearest first [0, 100]
  bool descriptor = true;          // also verify the best Scan Context match
  double descriptor_max_distance = 0.3;  // Scan Context distance a descriptor candidate needs [0, 1]
  int submap_half_width = 2;       // verification target: scans i − w … i + w [0, 100]
  double verify_max_dist = 2.0;    // m, first correspondence distance of the verification ICP (0, 1e4]
  double verify_min_dist = 0.3;    // m, final one (0, verify_max_dist]
  int verify_iterations = 40;      // [1, 10000]
  double min_overlap = 0.5;        // inlier share at the final distance a loop edge needs [0, 1]
  // A verified edge is registered once more from the verification's result with the
  // mapper's own minimiser and down to its final correspondence distance, when that is
  // at most half of verify_min_dist: the verification's 0.3 m point-to-point only tells a match
  // from a non-match, and an edge placed to a few cm would bend a map registered to 1-2 cm
  // (a small arena) instead of closing it. In long corridors the mapper's point-to-plane
  // slides along the corridor, and two consecutive scans' refined edges then agree on the
  // same wrong place and pass the cycle check (a simulated long-corridor run went from 5.4
  // to 63 cm ATE); so a refinement that moves the edge by more than verify_min_dist or
  // agree_deg is not kept (LoopEvent::note). Off by default: with that guard it is no
  // better than without it on the runs measured (docs/mapping.md).
  bool refine = false;
  double agree_m = 0.3;            // an edge within this of the current poses is taken at once (m) [0, 1e4]
  double agree_deg = 1.5;          // deg [0, 180]
  double consistency_m = 0.5;      // cycle check of two pending edges (m) [0, 1e4]
  double consistency_deg = 2.0;    // deg [0, 180]
  int confirm_window = 8;          // scans within which a pending edge must be confirmed [1, 1e6]
  DriftModel drift;
  ScanContextParams scan_context;
  void validate() const;           // names the field and its range
};

// One candidate and what became of it (the mapper's report lists them).
struct LoopEvent {
  int i = 0, j = 0;
  std::string source;              // "position" | "descriptor"
  std::string outcome;             // "accepted", "pending", "confirmed", or why it was refused
  double inlier_ratio = 0.0;
  double rmse = 0.0;               // m
  double correction_m = 0.0;       // ‖t‖ of the correction the edge implies for scan j
  double correction_deg = 0.0;
  std::string note;                // what else happened to it (a refinement that slid and was not kept)
};

// A verified loop edge: p_i = T_i_j · p_j, with the LUM-style information.
struct LoopEdge {
  int i = 0, j = 0;
  Transform T_i_j = Transform::Identity();
  Eigen::Matrix<double, 6, 6> information = Eigen::Matrix<double, 6, 6>::Identity();
  double inlier_ratio = 0.0;
  double rmse = 0.0;
};

// What the mapper hands the loop closer about the run so far (views, not owned).
struct LoopContext {
  // Per scan, own frame. Spans, not the mapper's vectors: a detection running beside the
  // mapper (LoopClosureParams::async) keeps them valid while the mapper appends scans.
  std::span<const std::span<const Point3f>> reduced;
  std::span<const Transform> poses;               // current T_map_scan per scan
  std::span<const char> accepted;                 // per scan: merged into the map
  // The mapper's registration settings for scan j (minimiser, final correspondence
  // distance): a verified edge is refined with them (LoopClosureParams::refine); nullptr = not.
  const IcpParams* registration = nullptr;
};

class LoopCloser {
 public:
  // `search`: the verification kd-tree's settings (MapperParams::search). Validates.
  LoopCloser(LoopClosureParams params, IcpParams icp_base, SearchParams search = {});

  // Scan j was added with pose T_map_j; `prev` is the scan it was registered from
  // (-1 for the first scan), T_prev_j the relative pose of that step.
  void add_scan(int j, std::span<const Point3f> reduced, const Transform& T_map_j, int prev,
                const Transform& T_prev_j);

  // Candidates for scan j, verification and the consistency check. Returns the
  // edges to add to the graph now (empty: nothing); `correct` is set when they
  // imply a correction of the poses (a loop closes), unset when they only refine.
  std::vector<LoopEdge> detect(int j, const LoopContext& ctx, bool* correct);

  // After the mapper corrected the poses (a loop closed at j with scan i): the
  // uncertainty at j falls back to i's plus one step.
  void loop_closed(int i, int j);

  double search_radius(int j) const;
  const std::vector<LoopEvent>& events() const { return events_; }
  const LoopClosureParams& params() const { return params_; }

 private:
  std::optional<LoopEdge> verify(int i, int j, const LoopContext& ctx, const Transform& T_i_j_guess,
                                 const std::string& source);
  bool consistent(const LoopEdge& a, const LoopEdge& b, const LoopContext& ctx) const;

  LoopClosureParams params_;
  IcpParams icp_;
  SearchParams search_;
  std::vector<Matrix6d> sigma_;          // per scan, pose covariance since the last loop
  std::vector<ScanContext> contexts_;    // per scan
  std::vector<LoopEdge> pending_;
  std::vector<LoopEvent> events_;
  int last_agreeing_ = -2;               // last scan that got a loop edge agreeing with its pose
  std::vector<char> eligible_;           // per earlier scan: may close a loop with the scan in detect()
};

}  // namespace rescuemap
