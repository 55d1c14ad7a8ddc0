#pragma once
// Every parameter of the mapper, with its default in one place. The app layer
// maps YAML keys and CLI flags onto these structs; nothing else holds defaults.

#include <string>

#include "rescuemap/icp/icp_params.hpp"
#include "rescuemap/mapping/adaptive.hpp"
#include "rescuemap/mapping/loop_closure.hpp"
#include "rescuemap/mapping/rejection.hpp"
#include "rescuemap/mapping/sparse_point_map.hpp"
#include "rescuemap/mapping/voxel_reduce.hpp"
#include "rescuemap/search/factory.hpp"

namespace rescuemap {

// SYSTEM.md §5 / thesis 4.3.
enum class Strategy {
  kOdometry,          // the initial poses as they are (the thesis's baseline)
  kPairwise,          // each scan against the previous (accepted) one, chaining transforms
  kPairwiseIterated,  // pairwise, then repeated over the chain until the poses stop changing ("Paarweise Registrierung II")
  kMetascan,          // each scan against the union of all earlier registered scans (the default)
};
// "odometry", "pairwise", "pairwise-iterated", "metascan"; unknown names throw InvalidArgument listing them.
Strategy strategy_from_name(const std::string& name);
std::string strategy_name(Strategy strategy);

// Stop rule of pairwise-iterated: another pass over the chain while some pose
// moved by more than these bounds in the last pass.
struct IterateParams {
  int max_passes = 10;             // passes over the chain after the sequence; [1, 1000]
  double tolerance_m = 1e-4;       // m; [0, 10]
  double tolerance_deg = 0.01;     // deg; [0, 180]
  void validate() const;
};

// Global relaxation after the sequence (finish()), LUM-style (Borrmann,
// Elseberg, Lingemann, Nüchter, Hertzberg 2008, "Globally consistent 3D mapping
// with scan matching", RAS 56(2)): besides the graph's own edges (sequential
// registrations, odometry, the loop edges found while mapping), every pair of
// accepted scans that overlaps under the current poses is linked: scan j is
// registered pairwise (own frames, ICP from the current relative pose) against the
// link_max_per_scan nearest earlier scans i with ‖t_i − t_j‖ <= link_dist and
// j − i >= link_min_gap; a registration with an inlier share >= link_min_overlap
// becomes a link with the point-pair information (icp_information). The pose graph
// is relaxed (pose_graph.hpp), the links are registered again from the new poses,
// and so on for up to `rounds` rounds until no pose moves more than the tolerance
// (LUM recomputes its point pairs between iterations the same way).
struct RelaxMapperParams {
  bool enabled = false;              // run the relaxation in finish() (off by default: docs/mapping.md, what it costs and gives)
  double link_dist = 10.0;           // m, largest scanner distance of a link; 0 = only the graph's edges [0, 1e4]
  int link_min_gap = 2;              // scans apart in the sequence at least (1 = consecutive too) [1, 1e6]
  int link_max_per_scan = 4;         // links per scan, nearest first [1, 1000]
  double link_min_overlap = 0.5;     // inlier share a link registration needs [0, 1]
  int link_iterations = 20;          // ICP iterations of a link registration (0 = icp.max_iterations) [0, 100000]
  int rounds = 3;                    // relaxation rounds, links registered anew before each [1, 100]
  double round_tolerance_m = 0.01;   // m: stop when no pose moved more than this in a round [0, 1e4]
  double round_tolerance_deg = 0.1;  // deg [0, 180]
  int max_iterations = 50;           // Levenberg-Marquardt iterations per relaxation [1, 10000]
  // A registration edge that the relaxed poses contradict by more than this is an outlier:
  // switched off, and the graph relaxed again (at most 3 times per relaxation).
  // 0 = derived: twice the final correspondence distance of the mapper's registrations
  // (what one registration cannot tell apart is about that distance). The fixed 0.1 m of
  // before switched off good edges on hannover1 (20-25 cm floor), where the relaxation then
  // read 0.136 m on the revisits instead of 0.121 m; the demo's 5 cm floor derives the same 0.1 m.
  double outlier_m = 0.0;            // m [1e-6, 1e4] or 0 = derived
  double outlier_deg = 1.0;          // deg [1e-6, 180]
  void validate() const;
};

// The translation bound of the relaxation's outlier test: relax.outlier_m when set, else
// twice the final correspondence distance of `icp` (the mapper's registrations as they
// run, the adaptive distance included).
inline double relax_outlier_bound(const RelaxMapperParams& relax, const IcpParams& icp) {
  return relax.outlier_m > 0.0 ? relax.outlier_m : 2.0 * final_distance(icp);
}

struct MapperParams {
  Strategy strategy = Strategy::kMetascan;
  // The ICP layer's parameters (distance schedule: max_dist, shrink, min_dist). In the
  // mapper icp.max_dist = 0 (the default) means "adaptive": the first correspondence
  // distance of every registration follows the odometry's residual (AdaptiveParams).
  // At most 150 iterations (the ICP layer's 50 stop point-to-point ICP short in the
  // arena's lanes, where it slides slowly; docs/mapping.md "Adaptive defaults"): the
  // relative-MSE rule ends most registrations earlier.
  //
  // The minimiser is GICP (Segal et al. 2009), not the ICP layer's point-to-point: on
  // the simulated runs point-to-point is biased by the scanners' sampling even from the
  // true poses (spinning LiDAR in the outdoor yard: 8.4 cm ATE against GICP's 0.8 cm), and
  // it slides along corridors; on hannover1 GICP is as consistent or slightly more. The
  // covariances' ε is 1e-2 here (the ICP layer keeps Segal's 1e-3): with 1e-3 one sparse
  // corridor run broke (docs/mapping.md, "Adaptive defaults", has the table of both).
  IcpParams icp = [] {
    IcpParams p;
    p.max_dist = 0.0;
    p.max_iterations = 150;
    p.minimizer = MinimizerKind::kGicp;
    p.covariance.epsilon = 1e-2;
    return p;
  }();
  // Reduction of every scan before matching; voxel.size = 0 with adaptive.voxel (the
  // default) derives the size from the first scan's range (AdaptiveParams).
  VoxelParams voxel;
  SparseMapParams sparse_map;      // thinning of the metascan / map points
  AdaptiveParams adaptive;         // the data-adaptive rules (adaptive.hpp)
  RejectionParams rejection;
  IterateParams iterate;
  RelaxMapperParams relax;
  LoopClosureParams loop;          // online loop closing (loop_closure.hpp); not for odometry / pairwise-iterated
  std::string search_backend = "kdtree";  // index over the previous scan for pairwise (search factory names)
  // The metascan's index: "incremental" (the search layer's IncrementalIndex, points
  // added per scan), or a search factory name (kdtree, nanoflann, ...) rebuilt over the
  // metascan before each registration that follows a merge.
  std::string metascan_backend = "kdtree";
  // Build the rebuilt metascan index per scan only over the map points a registration
  // can reach (a ball around the guess's position: the scan's largest range + (1 +
  // metascan_crop_margin) x icp.max_dist), not the whole map; a result that moved a
  // point beyond the margin is registered again against the whole map, so the final
  // correspondences are the whole map's. No effect with the incremental index.
  bool metascan_crop = true;
  double metascan_crop_margin = 2.0;  // x icp.max_dist, [0, 100]
  // Settings of both indexes above (leaf size; flann-rand's trees and checks): the
  // defaults are each backend's tuned ones (search_schema.hpp).
  SearchParams search;
  int min_points = 20;             // a reduced scan with fewer points is rejected; [3, 1e9]
  int threads = 1;                 // explicit (TBB task_arena); poses are identical for every count; [1, 256]
  void validate() const;           // validates the sub-structs too, naming the field
};

}  // namespace rescuemap
