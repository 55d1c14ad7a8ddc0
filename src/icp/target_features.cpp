#include "rescuemap/icp/target_features.hpp"

namespace rescuemap {

TargetFeatures target_features(std::span<const Point3f> points, const IcpParams& params) {
  TargetFeatures f;
  if (params.minimizer == MinimizerKind::kPointToPlane) {
    NormalParams np;
    np.threads = params.threads;
    f.normals = estimate_normals(points, np);
  } else if (uses_covariances(params.minimizer)) {
    CovarianceParams cp = params.covariance;
    cp.threads = params.threads;
    f.covariances = estimate_covariances(points, cp);
  }
  return f;
}

}  // namespace rescuemap
