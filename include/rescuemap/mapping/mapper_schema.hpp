#pragma once
// The schema of MapperParams and of every struct it holds (rescuemap/config/
// schema.hpp): the keys of a map profile (profiles/map-default.yaml is
// to_yaml(mapper_schema(), MapperParams{}) plus the map command's input:
// section), the serve profile's mapper: section, the demo's profile and the
// docs table (docs/config.md). Units: metres, degrees where a key says _deg.
// The structs' validate() check these ranges through the schema (naming the
// field as a profile spells it); cross-field rules (max_radius >= min_radius,
// verify_min_dist <= verify_max_dist, ...) stay written out there.

#include <string>
#include <utility>
#include <vector>

#include "rescuemap/config/schema.hpp"
#include "rescuemap/icp/icp_schema.hpp"
#include "rescuemap/mapping/mapper_params.hpp"
#include "rescuemap/search/search_schema.hpp"

namespace rescuemap {

inline const config::Schema<VoxelParams>& voxel_schema() {
  static const config::Schema<VoxelParams> s = [] {
    config::Schema<VoxelParams> x;
    x.num("size", &VoxelParams::size, "m", config::Range::closed(0, 100),
          "cube edge; 0 = derived from the first scan (adaptive.voxel), or off")
        .enumeration("mode", &VoxelParams::mode, {VoxelMode::kCentroid, VoxelMode::kFirst}, voxel_mode_name,
                     voxel_mode_from_name, "the point a cube keeps: the centroid of its points, or the first");
    return x;
  }();
  return s;
}

inline const config::Schema<SparseMapParams>& sparse_map_schema() {
  static const config::Schema<SparseMapParams> s = [] {
    config::Schema<SparseMapParams> x;
    x.boolean("enabled", &SparseMapParams::enabled, "false = the metascan keeps every registered point")
        .num("min_dist", &SparseMapParams::min_dist, "m", config::Range::closed(1e-4, 10),
             "d_min (thesis minDist = 10 mm)");
    return x;
  }();
  return s;
}

inline const config::Schema<AdaptiveParams>& adaptive_schema() {
  using P = AdaptiveParams;
  using config::Range;
  static const config::Schema<AdaptiveParams> s = [] {
    config::Schema<AdaptiveParams> x;
    x.num("initial_max_dist", &P::initial_max_dist, "m", Range::open_closed(0, 1e6),
          "correspondence distance before the first sample (KISS-ICP initial_threshold)")
        .num("min_max_dist", &P::min_max_dist, "m", Range::closed(0, 1e6),
             "lower bound; 0 = min_voxels x the voxel size (no voxel: the first scan's median point spacing)")
        .num("min_voxels", &P::min_voxels, "", Range::closed(0, 1000), "lower bound in voxel edges when min_max_dist = 0")
        .num("max_max_dist", &P::max_max_dist, "m", Range::closed(0, 1e6), "upper bound; 0 = none")
        .num("sigma_factor", &P::sigma_factor, "", Range::open_closed(0, 100),
             "distance = factor x sigma of the model deviation (KISS-ICP: 3)")
        .num("min_motion", &P::min_motion, "m", Range::closed(0, 1e6),
             "a smaller model deviation is not counted (KISS-ICP min_motion_th)")
        .num("range_quantile", &P::range_quantile, "", Range::open_closed(0, 1),
             "quantile of the point ranges that stands for the scan's range")
        .integer("shrink_iterations", &P::shrink_iterations, "", Range::closed(0, 100000),
                 "with icp.shrink = 1: iterations from the adaptive distance down to the lower bound; 0 = fixed")
        .boolean("voxel", &P::voxel, "derive the voxel size from the first scan when voxel.size = 0; false = no reduction")
        .integer("voxel_points", &P::voxel_points, "", Range::closed(100, 1e8),
                 "the derived voxel keeps about this many points of the first scan")
        .num("sparse_fraction", &P::sparse_fraction, "", Range::closed(0, 10),
             "with a derived voxel, the sparse map's d_min is at least this share of the voxel edge");
    return x;
  }();
  return s;
}

inline const config::Schema<RejectionParams>& rejection_schema() {
  using P = RejectionParams;
  static const config::Schema<RejectionParams> s = [] {
    config::Schema<RejectionParams> x;
    x.num("max_jump_translation", &P::max_jump_translation, "m", config::Range::closed(0.001, 1e6),
          "largest plausible odometry step between consecutive scans")
        .num("max_jump_rotation_deg", &P::max_jump_rotation_deg, "deg", config::Range::closed(0.001, 180),
             "largest plausible odometry rotation between consecutive scans")
        .num("min_inlier_ratio", &P::min_inlier_ratio, "", config::Range::closed(0, 1),
             "correspondence share (ICP inliers / scan points) below which a scan is rejected")
        .boolean("bridge", &P::bridge,
                 "a scan that fails the share test right after one rejected for its share alone is registered "
                 "against that one and placed by the pair when it passes (pairwise-iterated: not used)")
        .num("bridge_min_inlier_ratio", &P::bridge_min_inlier_ratio, "", config::Range::closed(0, 1),
             "the share the rejected scan must have reached for the bridge");
    return x;
  }();
  return s;
}

inline const config::Schema<IterateParams>& iterate_schema() {
  using P = IterateParams;
  static const config::Schema<IterateParams> s = [] {
    config::Schema<IterateParams> x;
    x.integer("max_passes", &P::max_passes, "", config::Range::closed(1, 1000), "passes over the chain at most")
        .num("tolerance_m", &P::tolerance_m, "m", config::Range::closed(0, 10),
             "stop when no pose moved more than this in a pass")
        .num("tolerance_deg", &P::tolerance_deg, "deg", config::Range::closed(0, 180), "the same in rotation");
    return x;
  }();
  return s;
}

inline const config::Schema<RelaxMapperParams>& relax_schema() {
  using P = RelaxMapperParams;
  using config::Range;
  static const config::Schema<RelaxMapperParams> s = [] {
    config::Schema<RelaxMapperParams> x;
    x.boolean("enabled", &P::enabled,
              "off by default: on hannover1 0.0009 m better on the revisits for 2.5x the time (docs/mapping.md)")
        .num("link_dist", &P::link_dist, "m", Range::closed(0, 1e4),
             "link scans whose scanner positions are within this; 0 = only the graph's own edges")
        .integer("link_min_gap", &P::link_min_gap, "", Range::closed(1, 1e6),
                 "a link joins scans at least this many apart in the sequence (1 = consecutive too)")
        .integer("link_max_per_scan", &P::link_max_per_scan, "", Range::closed(1, 1000),
                 "links per scan, nearest first")
        .num("link_min_overlap", &P::link_min_overlap, "", Range::closed(0, 1),
             "inlier share a link registration needs")
        .integer("link_iterations", &P::link_iterations, "", Range::closed(0, 100000),
                 "ICP iterations of a link registration (0 = icp.max_iterations)")
        .integer("rounds", &P::rounds, "", Range::closed(1, 100), "rounds of link registration + relaxation")
        .num("round_tolerance_m", &P::round_tolerance_m, "m", Range::closed(0, 1e4),
             "stop when no pose moved more than this in a round")
        .num("round_tolerance_deg", &P::round_tolerance_deg, "deg", Range::closed(0, 180), "the same in rotation")
        .integer("max_iterations", &P::max_iterations, "", Range::closed(1, 10000),
                 "Levenberg-Marquardt iterations per relaxation")
        .num("outlier_m", &P::outlier_m, "m", Range::closed(1e-6, 1e4).or_special(0, "derived"),
             "a registration edge the relaxed poses contradict by more is switched off; 0 = twice the final "
             "correspondence distance")
        .num("outlier_deg", &P::outlier_deg, "deg", Range::closed(1e-6, 180), "the same in rotation");
    return x;
  }();
  return s;
}

inline const config::Schema<DriftModel>& drift_schema() {
  using P = DriftModel;
  using config::Range;
  static const config::Schema<DriftModel> s = [] {
    config::Schema<DriftModel> x;
    x.num("drift_translation", &P::drift_translation, "m/m", Range::closed(0, 1),
          "sigma per metre travelled, per axis (uncertainty model)")
        .num("floor_translation", &P::floor_translation, "m", Range::closed(0, 10), "sigma per step")
        .num("drift_rotation_deg", &P::drift_rotation_deg, "deg/m", Range::closed(0, 90),
             "sigma per metre travelled")
        .num("floor_rotation_deg", &P::floor_rotation_deg, "deg", Range::closed(0, 90), "sigma per step");
    return x;
  }();
  return s;
}

// Flattened into loop: as scan_context_<key> (the profile's spelling).
inline const config::Schema<ScanContextParams>& scan_context_schema() {
  using P = ScanContextParams;
  using config::Range;
  static const config::Schema<ScanContextParams> s = [] {
    config::Schema<ScanContextParams> x;
    x.integer("rings", &P::num_rings, "", Range::closed(2, 200), "radial bins of the descriptor")
        .integer("sectors", &P::num_sectors, "", Range::closed(4, 720), "angular bins of the descriptor")
        .num("max_radius", &P::max_radius, "m", Range::closed(1e-6, 1e4), "points farther away are left out")
        .num("height_offset", &P::height_offset, "m", Range::closed(0, 100),
             "below the scanner where heights start");
    return x;
  }();
  return s;
}

inline const config::Schema<LoopClosureParams>& loop_schema() {
  using P = LoopClosureParams;
  using config::Range;
  static const config::Schema<LoopClosureParams> s = [] {
    config::Schema<LoopClosureParams> x;
    x.boolean("enabled", &P::enabled, "search for loops while mapping")
        .boolean("async", &P::async,
                 "verify scan j's candidates on a second thread while scan j+1 is registered; apply after its merge "
                 "(false: within scan j's add_scan; docs/mapping.md)")
        .integer("min_gap", &P::min_gap, "", Range::closed(1, 1e6),
                 "a loop candidate is at least this many scans back ...")
        .boolean("excursion", &P::excursion,
                 "... or fewer, when the run left the search radius in between (a loop shorter than min_gap scans)")
        .integer("min_excursion_gap", &P::min_excursion_gap, "", Range::closed(1, 1e6),
                 "scans back at least for such a candidate (keeps the verification submap off its neighbours)")
        .num("min_radius", &P::min_radius, "m", Range::closed(0, 1e4), "search radius right after a closed loop")
        .num("max_radius", &P::max_radius, "m", Range::closed(0, 1e4), "largest search radius (>= min_radius)")
        .num("sigma_factor", &P::sigma_factor, "", Range::closed(0, 100),
             "search radius = factor x position sigma propagated along the graph")
        .integer("max_candidates", &P::max_candidates, "", Range::closed(0, 100),
                 "position candidates verified per scan, nearest first")
        .boolean("descriptor", &P::descriptor, "also verify the best Scan Context match (Kim & Kim 2018)")
        .num("descriptor_max_distance", &P::descriptor_max_distance, "", Range::closed(0, 1),
             "Scan Context distance a descriptor candidate needs")
        .integer("submap_half_width", &P::submap_half_width, "", Range::closed(0, 100),
                 "verification target: scans i-w .. i+w")
        .num("verify_max_dist", &P::verify_max_dist, "m", Range::closed(1e-6, 1e4),
             "first correspondence distance of the verification ICP")
        .num("verify_min_dist", &P::verify_min_dist, "m", Range::closed(1e-6, 1e4),
             "final one (<= verify_max_dist)")
        .integer("verify_iterations", &P::verify_iterations, "", Range::closed(1, 10000),
                 "ICP iterations of a verification")
        .num("min_overlap", &P::min_overlap, "", Range::closed(0, 1),
             "inlier share at the final distance a loop edge needs")
        .boolean("refine", &P::refine,
                 "register a verified edge again with the mapper's minimiser down to its final distance")
        .num("agree_m", &P::agree_m, "m", Range::closed(0, 1e4),
             "an edge this close to the current poses is taken at once")
        .num("agree_deg", &P::agree_deg, "deg", Range::closed(0, 180), "the same in rotation")
        .num("consistency_m", &P::consistency_m, "m", Range::closed(0, 1e4), "cycle check of two pending edges")
        .num("consistency_deg", &P::consistency_deg, "deg", Range::closed(0, 180), "the same in rotation")
        .integer("confirm_window", &P::confirm_window, "", Range::closed(1, 1e6),
                 "scans within which a pending edge must be confirmed")
        .nest("", &P::drift, drift_schema())
        .nest("scan_context_", &P::scan_context, scan_context_schema());
    return x;
  }();
  return s;
}

inline const config::Schema<MapperParams>& mapper_schema() {
  using P = MapperParams;
  using config::Range;
  static const config::Schema<MapperParams> s = [] {
    config::Schema<MapperParams> x;
    x.enumeration("strategy", &P::strategy,
                  {Strategy::kOdometry, Strategy::kPairwise, Strategy::kPairwiseIterated, Strategy::kMetascan},
                  strategy_name, strategy_from_name, "registration strategy (SYSTEM.md section 5, thesis 4.3)")
        .integer("threads", &P::threads, "", Range::closed(1, 256),
                 "worker threads (ICP, sparse map); poses are identical for every count")
        .integer("min_points", &P::min_points, "", Range::closed(3, 1e9),
                 "a scan with fewer points after the voxel reduction is rejected")
        .text("search_backend", &P::search_backend,
              "index over the previous scan for pairwise (brute, kdtree, nanoflann, ann, flann, ...)")
        .text("metascan_backend", &P::metascan_backend,
              "metascan index: incremental (grows per scan), or a backend above rebuilt per scan")
        .boolean("metascan_crop", &P::metascan_crop,
                 "rebuild the metascan index over the map points within reach of the scan only (a ball around the "
                 "guess; a result that moved beyond metascan_crop_margin is registered against the whole map)")
        .num("metascan_crop_margin", &P::metascan_crop_margin, "x icp.max_dist", Range::closed(0, 100),
             "how far a registration may move the scan before the crop cannot vouch for it (the crop's radius is "
             "the scan's largest range + (1 + margin) x icp.max_dist)")
        .nest("search.", &P::search, search_schema(),
              "settings of both indexes (search_backend, metascan_backend): leaf size; flann-rand accuracy")
        .nest("icp.", &P::icp, icp_schema(),
              "the ICP layer (SYSTEM.md section 4); the first stopping rule that fires ends the loop")
        .nest("voxel.", &P::voxel, voxel_schema(), "reduction of every scan before matching (one point per cube)")
        .nest("sparse_map.", &P::sparse_map, sparse_map_schema(),
              "Holz & Behnke 2010: a point joins the map only if no map point is within min_dist")
        .nest("adaptive.", &P::adaptive, adaptive_schema(),
              "data-adaptive rules (mapping/adaptive.hpp, docs/mapping.md \"Adaptive defaults\")")
        .nest("rejection.", &P::rejection, rejection_schema(),
              "a rejected scan keeps its odometry pose and is not merged; the run goes on")
        .nest("iterate.", &P::iterate, iterate_schema(),
              "pairwise-iterated (\"Paarweise Registrierung II\"): passes over the chain at the end")
        .nest("relax.", &P::relax, relax_schema(),
              "global relaxation in finish(), LUM-style (mapper_params.hpp): links + pose-graph LM, in rounds")
        .nest("loop.", &P::loop, loop_schema(),
              "online loop closing while mapping (loop_closure.hpp; metascan and pairwise)");
    return x;
  }();
  return s;
}

// The six keys of serve's old flattened mapper: section (before issue 16),
// still read with a deprecation warning: {old key, current key}. `threads`
// kept its name; its old second effect (icp.threads) is the mapper's own now.
inline const std::vector<std::pair<std::string, std::string>>& legacy_mapper_aliases() {
  static const std::vector<std::pair<std::string, std::string>> a = {
      {"max_dist", "icp.max_dist"}, {"max_iterations", "icp.max_iterations"}, {"voxel", "voxel.size"}};
  return a;
}

}  // namespace rescuemap
