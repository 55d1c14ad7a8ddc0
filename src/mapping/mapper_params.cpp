#include "rescuemap/mapping/mapper_params.hpp"

#include "rescuemap/core/error.hpp"

namespace rescuemap {

Strategy strategy_from_name(const std::string& name) {
  if (name == "odometry") return Strategy::kOdometry;
  if (name == "pairwise") return Strategy::kPairwise;
  if (name == "pairwise-iterated") return Strategy::kPairwiseIterated;
  if (name == "metascan") return Strategy::kMetascan;
  throw InvalidArgument("strategy = '" + name + "' is not one of: odometry, pairwise, pairwise-iterated, metascan");
}

std::string strategy_name(Strategy strategy) {
  switch (strategy) {
    case Strategy::kOdometry: return "odometry";
    case Strategy::kPairwise: return "pairwise";
    case Strategy::kPairwiseIterated: return "pairwise-iterated";
    case Strategy::kMetascan: return "metascan";
  }
  return "metascan";
}

void IterateParams::validate() const {
  require_in_range("iterate.max_passes", max_passes, 1, 1000);
  require_in_range("iterate.tolerance_m", tolerance_m, 0.0, 10.0);
  require_in_range("iterate.tolerance_deg", tolerance_deg, 0.0, 180.0);
}

void RelaxMapperParams::validate() const {
  require_in_range("relax.link_dist", link_dist, 0.0, 1e4);
  require_in_range("relax.link_min_gap", link_min_gap, 1, 1000000);
  require_in_range("relax.link_max_per_scan", link_max_per_scan, 1, 1000);
  require_in_range("relax.link_min_overlap", link_min_overlap, 0.0, 1.0);
  require_in_range("relax.link_iterations", link_iterations, 0, 100000);
  require_in_range("relax.rounds", rounds, 1, 100);
  require_in_range("relax.round_tolerance_m", round_tolerance_m, 0.0, 1e4);
  require_in_range("relax.round_tolerance_deg", round_tolerance_deg, 0.0, 180.0);
  require_in_range("relax.max_iterations", max_iterations, 1, 10000);
  require_in_range("relax.outlier_m", outlier_m, 1e-6, 1e4);
  require_in_range("relax.outlier_deg", outlier_deg, 1e-6, 180.0);
}

void MapperParams::validate() const {
  try {
    IcpParams checked = icp;
    if (checked.max_dist == 0.0) checked.max_dist = adaptive.initial_max_dist;  // 0 = adaptive
    checked.validate();
  } catch (const InvalidArgument& e) {
    throw InvalidArgument(std::string("icp.") + e.what());  // name the field as the profile spells it
  }
  voxel.validate();
  sparse_map.validate();
  rejection.validate();
  iterate.validate();
  relax.validate();
  loop.validate();
  adaptive.validate();
  require_in_range("min_points", min_points, 3, 1e9);
  require_in_range("threads", threads, 1, 256);
  if (metascan_backend.empty())
    throw InvalidArgument("metascan_backend must be 'incremental' or a search backend name (e.g. kdtree)");
  if (search_backend.empty()) throw InvalidArgument("search_backend must name a search backend (e.g. kdtree)");
}

}  // namespace rescuemap
