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

struct MapperParams {
  Strategy strategy = Strategy::kMetascan;
  IcpParams icp;                   // the ICP layer's parameters (distance schedule: max_dist, shrink, min_dist)
  VoxelParams voxel;               // reduction of every scan before matching (off by default)
  SparseMapParams sparse_map;      // thinning of the metascan / map points
  RejectionParams rejection;
  IterateParams iterate;
  std::string search_backend = "kdtree";  // index over the previous scan for pairwise (search factory names)
  int min_points = 20;             // a reduced scan with fewer points is rejected; [3, 1e9]
  int threads = 1;                 // explicit (TBB task_arena); poses are identical for every count; [1, 256]
  void validate() const;           // validates the sub-structs too, naming the field
};

}  // namespace rescuemap
