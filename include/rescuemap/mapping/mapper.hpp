#pragma once
// The mapper: turns a sequence of 3D scans with rough (odometry) poses into one
// consistent map, with the strategy chosen in MapperParams (SYSTEM.md §5).
//
// For scan i the initial guess is its odometry step applied on top of the last
// registered pose, as 3DTK does: T_map_i⁰ = T_map_{i-1} · T_odom_{i-1}⁻¹ · T_odom_i.
// The first scan defines the map frame's placement: T_map_0 = T_odom_0.
//
// The live server (server/) and the CLI call this interface; changing the
// meaning of a member changes theirs, so new behaviour comes as new members.

#include <cstddef>
#include <cstdint>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "rescuemap/core/point_cloud.hpp"
#include "rescuemap/core/transform.hpp"
#include "rescuemap/mapping/loop_closure.hpp"
#include "rescuemap/mapping/mapper_params.hpp"
#include "rescuemap/mapping/scan_graph.hpp"

namespace rescuemap {

struct ScanInput {
  PointCloud cloud;                                  // in the scan frame, metres
  Transform T_odom_scan = Transform::Identity();     // odometry (initial) pose
  double stamp = 0.0;                                // s, or the scan index when the input has none
};

struct ScanReport {
  int index = 0;
  bool accepted = true;          // merged into the map
  std::string reason;            // why not (empty when accepted)
  int iterations = 0;            // ICP iterations (0 for odometry / the first scan)
  double rmse = 0.0;             // m, ICP RMSE over the last iteration's pairs
  double inlier_ratio = 0.0;     // correspondence share (inliers / reduced scan points)
  double time_ms = 0.0;          // wall time of add_scan for this scan
  std::size_t points = 0;        // points of the scan as given
  Transform T_map_scan = Transform::Identity();  // pose when the scan was added (pose(i) is the current one)
  // Added beyond the pinned fields:
  std::size_t reduced_points = 0;  // after the voxel reduction (what ICP saw)
  bool converged = true;           // ICP met its epsilon before max_iterations
  double stamp = 0.0;
  // Where time_ms went (ms): voxel reduction, registration (ICP incl. its index
  // queries; the pairwise index build too), map insertion (sparse map + metascan index add).
  double reduce_ms = 0.0;
  double register_ms = 0.0;
  double merge_ms = 0.0;
  // Online loop closing for this scan (loop_closure.hpp): the search, the
  // verifications, and when a loop closed, the correction (error distribution,
  // relaxation, moving the map). With loop.async the search and verifications run
  // beside the next scan's registration, and so does the correction's computation (its
  // application runs in the next add_scan), so only loop_wait_ms of them is in the next
  // scan's time_ms (without async: all of it in this scan's). Filled in when the detection ends (the report returned by
  // add_scan has the bookkeeping part only; reports() has the whole once the next scan
  // was added or finish() ran).
  double loop_ms = 0.0;
  double loop_correct_ms = 0.0;    // of which the correction (ELCH, relaxation, moving the map), 0 without one
  double loop_apply_ms = 0.0;      // of which in the mapper's thread (poses written back, map points moved)
  double loop_wait_ms = 0.0;       // how long the next add_scan waited for this scan's detection and applied it
  int loop_edges = 0;              // loop edges this scan added to the graph
  bool loop_closed = false;        // a correction ran after this scan (pose_version bumped)
  // The sizes this scan was registered with (adaptive.hpp): the voxel edge (0 = none) and
  // the first correspondence distance, the adaptive one when icp.max_dist = 0.
  double voxel_size = 0.0;         // m
  double max_dist = 0.0;           // m
  // Metascan (MapperParams::metascan_crop): points of the index the chosen registration
  // matched against, and how many of this scan's registrations ran again against the
  // whole map because the cropped one could not vouch for its result.
  std::size_t target_points = 0;
  int crop_fallbacks = 0;
  std::string start;               // how the registration started: "odometry", or the yaw hypothesis that won after an odometry jump
};

// What the global relaxation in finish() did (RelaxMapperParams).
struct RelaxSummary {
  bool ran = false;
  int rounds = 0;              // relaxation rounds run
  int loop_candidates = 0;     // link registrations tried (all rounds)
  int loop_edges = 0;          // links accepted in the last round
  int outlier_edges = 0;       // registration edges switched off as contradicted by the relaxed poses
  double outlier_bound_m = 0;  // m, the translation bound they were tested against (relax_outlier_bound)
  int iterations = 0;          // Levenberg-Marquardt iterations
  bool converged = false;
  double initial_error = 0.0;  // Σ eᵀΩe over the scan graph before
  double final_error = 0.0;    // and after (outlier edges not counted)
  double time_ms = 0.0;        // loop closing + relaxation
};

class Mapper {
 public:
  explicit Mapper(MapperParams params);  // validates
  ~Mapper();
  Mapper(Mapper&&) noexcept;
  Mapper& operator=(Mapper&&) noexcept;

  // Registers and merges one scan; returns its report (valid until the next add_scan).
  const ScanReport& add_scan(ScanInput scan);
  // End of the sequence: pairwise-iterated refines the chain here, then (relax.enabled)
  // loop closing and the global relaxation, or (relaxation off) one optimisation of the
  // graph with the online loop edges added since the last correction; the map is
  // rebuilt from the new poses. Idempotent.
  void finish();
  // With loop.async: waits for the loop detection of the last scan added and applies it now
  // (its edges; a closure corrects the poses and moves the map), instead of at the next
  // add_scan. For a caller with no next scan at hand: a live robot standing still, a
  // figure taken mid-run. Without async (or with nothing pending) it does nothing. The
  // run's later poses then differ from a run that did not settle here (the next scan is
  // registered after the correction, as in the synchronous order).
  void settle_loop_detection();

  std::size_t num_scans() const;
  const std::vector<ScanReport>& reports() const;
  Transform pose(int index) const;                // current T_map_scan
  const PointCloud& scan_cloud(int index) const;  // the scan's points in its own frame, as given to add_scan
  std::span<const Point3f> map_points() const;    // metascan / sparse point map, map frame
  std::uint64_t pose_version() const;             // bumps whenever an EARLIER scan's pose changes
  const ScanGraph& graph() const;

  // Added beyond the pinned API:
  const MapperParams& params() const;
  double stamp(int index) const;
  const Transform& odometry(int index) const;     // T_odom_scan as given
  int passes() const;                             // pairwise-iterated passes run in finish()
  const RelaxSummary& relax_summary() const;      // the global relaxation in finish()
  // Every loop candidate and what became of it, up to the last detection that ended
  // (with loop.async the current scan's is published by the next add_scan or finish()).
  const std::vector<LoopEvent>& loop_events() const;
  int loop_closures() const;                      // corrections run while mapping

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace rescuemap
