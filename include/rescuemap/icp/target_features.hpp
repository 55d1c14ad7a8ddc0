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

// Normals use NormalParams' defaults (their sign does not matter to the
// point-to-plane residual); covariances params.covariance; both on
// params.threads, from a kd-tree of their own tuned for the k-NN
// (knn_tree_params: the target's search index is tuned for the ICP's 1-NN, and
// the extra build costs less than the k-NN saves).
TargetFeatures target_features(std::span<const Point3f> points, const IcpParams& params);

}  // namespace rescuemap
