#pragma once
// Every parameter of the mapper, with its default in one place. The app layer
// maps YAML keys and CLI flags onto these structs; nothing else holds defaults.

#include <string>

#include "rescuemap/icp/icp_params.hpp"
#include "rescuemap/mapping/rejection.hpp"
#include "rescuemap/mapping/sparse_point_map.hpp"
#include "rescuemap/mapping/voxel_reduce.hpp"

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

// Global relaxation after the sequence (finish()): loop closing, then a
// pose-graph optimisation over every edge of the scan graph (pose_graph.hpp).
// Loop closing: a scan j is registered (pairwise ICP, both scans' own frames,
// from the relative pose of the sequential pass) against the nearest earlier
// accepted scan i with ‖t_i − t_j‖ <= loop_closure_dist and j − i >= loop_min_gap;
// if its correspondence share reaches loop_min_inlier_ratio the result becomes a
// loop edge. Off by default (see docs/mapping.md for what it changes on hannover1).
struct RelaxMapperParams {
  bool enabled = false;              // run the relaxation in finish()
  double loop_closure_dist = 0.0;    // m, largest scanner distance for a loop candidate; 0 = no loop search [0, 1e4]
  int loop_min_gap = 10;             // scans apart in the sequence at least [1, 1e6]
  int loop_max_per_scan = 1;         // loop candidates tried per scan (nearest first) [1, 1000]
  double loop_min_inlier_ratio = 0.5;  // correspondence share a loop registration needs [0, 1]
  int max_iterations = 50;           // Levenberg-Marquardt iterations [1, 10000]
  // A registration edge that the relaxed poses contradict by more than this is an outlier:
  // switched off, and the graph relaxed again (at most 3 rounds).
  double outlier_m = 0.1;            // m [1e-6, 1e4]
  double outlier_deg = 1.0;          // deg [1e-6, 180]
  void validate() const;
};

struct MapperParams {
  Strategy strategy = Strategy::kMetascan;
  IcpParams icp;                   // the ICP layer's parameters (distance schedule: max_dist, shrink, min_dist)
  VoxelParams voxel;               // reduction of every scan before matching (off by default)
  SparseMapParams sparse_map;      // thinning of the metascan / map points
  RejectionParams rejection;
  IterateParams iterate;
  RelaxMapperParams relax;
  std::string search_backend = "kdtree";  // index over the previous scan for pairwise (search factory names)
  // The metascan's index: "incremental" (the search layer's IncrementalIndex, points
  // added per scan), or a search factory name (kdtree, nanoflann, ...) rebuilt over the
  // metascan before each registration that follows a merge.
  std::string metascan_backend = "incremental";
  int min_points = 20;             // a reduced scan with fewer points is rejected; [3, 1e9]
  int threads = 1;                 // explicit (TBB task_arena); poses are identical for every count; [1, 256]
  void validate() const;           // validates the sub-structs too, naming the field
};

}  // namespace rescuemap
