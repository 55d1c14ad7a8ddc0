#pragma once
// What a minimiser needs of a target beyond its points: normals for
// point-to-plane, covariances for GICP, nothing for the closed-form ones. One
// helper so every caller (register, the mapper's pairwise and metascan
// strategies) prepares a target the same way and every minimiser works in
// every strategy.

#include <span>
#include <vector>

#include "rescuemap/core/point_cloud.hpp"
#include "rescuemap/icp/covariances.hpp"
#include "rescuemap/icp/icp.hpp"
#include "rescuemap/icp/icp_params.hpp"
#include "rescuemap/icp/normals.hpp"
#include "rescuemap/search/nn_index.hpp"

namespace rescuemap {

struct TargetFeatures {
  std::vector<Point3f> normals;           // point-to-plane only
  std::vector<Covariance3f> covariances;  // GICP only
  // Points the target's spans at these (the features must outlive the target).
  void attach(RegistrationTarget& target) const {
    target.normals = normals;
    target.covariances = covariances;
  }
};

// `index` must be built over `points`. Normals use NormalParams' defaults
// (their sign does not matter to the point-to-plane residual); covariances
// params.covariance; both on params.threads.
TargetFeatures target_features(std::span<const Point3f> points, const NearestNeighborIndex& index,
                               const IcpParams& params);

}  // namespace rescuemap
