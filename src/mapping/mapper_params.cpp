#include "rescuemap/mapping/mapper_params.hpp"

#include "rescuemap/core/error.hpp"
#include "rescuemap/mapping/mapper_schema.hpp"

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

// The ranges are the schema's (mapper_schema.hpp), named as a profile spells them.
void IterateParams::validate() const { config::check(iterate_schema(), *this, "iterate."); }

void RelaxMapperParams::validate() const { config::check(relax_schema(), *this, "relax."); }

void MapperParams::validate() const {
  config::check(mapper_schema(), *this);  // every range of every section
  try {
    IcpParams checked = icp;
    if (checked.max_dist == 0.0) checked.max_dist = adaptive.initial_max_dist;  // 0 = adaptive
    checked.validate();  // its cross-field rules and what no profile sets (covariance, threads)
  } catch (const InvalidArgument& e) {
    throw InvalidArgument(std::string("icp.") + e.what());  // name the field as the profile spells it
  }
  loop.validate();      // cross-field rules
  adaptive.validate();  // cross-field rules (max_max_dist >= min_max_dist)
  if (metascan_backend.empty())
    throw InvalidArgument("metascan_backend must be 'incremental' or a search backend name (e.g. kdtree)");
  if (search_backend.empty()) throw InvalidArgument("search_backend must name a search backend (e.g. kdtree)");
}

}  // namespace rescuemap
