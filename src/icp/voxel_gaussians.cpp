#include "rescuemap/icp/voxel_gaussians.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>

#include "rescuemap/core/error.hpp"

namespace rescuemap {

double vgicp_resolution_for(std::span<const Point3f> points, const NearestNeighborIndex& index, int k) {
  if (points.size() < 2) throw InvalidArgument("vgicp_resolution_for: fewer than 2 points");
  const std::size_t kk = std::min<std::size_t>(static_cast<std::size_t>(std::max(k, 2)), points.size());
  const std::size_t step = std::max<std::size_t>(1, points.size() / 1000);
  std::vector<double> d;
  std::vector<Neighbor> nb;
  for (std::size_t i = 0; i < points.size(); i += step) {
    index.knn(points[i], kk, std::numeric_limits<float>::infinity(), nb);
    if (nb.size() == kk) d.push_back(std::sqrt(static_cast<double>(nb.back().sq_dist)));
  }
  if (d.empty()) throw InvalidArgument("vgicp_resolution_for: no neighbourhood found");
  auto mid = d.begin() + static_cast<std::ptrdiff_t>(d.size() / 2);
  std::nth_element(d.begin(), mid, d.end());
  // Coincident points (all neighbours at distance 0): no scale to take; a tiny cube
  // then keeps every distinct point apart, i.e. GICP's target.
  return std::max(*mid, 1e-6);
}

double vgicp_resolution(const IcpParams& params, std::span<const Point3f> points, const NearestNeighborIndex& index) {
  return params.vgicp_resolution > 0.0 ? params.vgicp_resolution
                                       : vgicp_resolution_for(points, index, params.covariance.k);
}

VoxelGaussians::VoxelGaussians(double resolution) : resolution_(resolution) {
  require_in_range("vgicp resolution", resolution, 1e-9, 1e6);
  inv_resolution_ = 1.0 / resolution;
}

void VoxelGaussians::clear() {
  cube_.clear();
  sum_p_.clear();
  sum_c_.clear();
  count_.clear();
  means_.clear();
  covs_.clear();
  is_touched_.clear();
  anchored_ = false;
  index_stale_ = true;
}

void VoxelGaussians::add(std::span<const Point3f> points, std::span<const Covariance3f> covariances) {
  if (points.size() != covariances.size())
    throw InvalidArgument("VoxelGaussians::add: " + std::to_string(covariances.size()) + " covariances for " +
                          std::to_string(points.size()) + " points");
  touched_.clear();
  for (std::size_t i = 0; i < points.size(); ++i) {
    if (!points[i].allFinite() || !covariances[i].allFinite()) continue;
    const Eigen::Vector3d p = points[i].cast<double>();
    if (!anchored_) {
      anchor_ = p;
      anchored_ = true;
    }
    const VoxelCoord key{voxel_coord(p.x(), inv_resolution_), voxel_coord(p.y(), inv_resolution_),
                         voxel_coord(p.z(), inv_resolution_)};
    const auto [it, fresh] = cube_.try_emplace(key, static_cast<std::uint32_t>(count_.size()));
    const std::uint32_t e = it->second;
    if (fresh) {
      sum_p_.emplace_back(Eigen::Vector3d::Zero());
      sum_c_.emplace_back(Eigen::Matrix3d::Zero());
      count_.push_back(0);
      means_.emplace_back(Point3f::Zero());
      covs_.emplace_back(Covariance3f::Identity());
      is_touched_.push_back(0);
    }
    sum_p_[e] += p - anchor_;
    sum_c_[e] += covariances[i].cast<double>();
    ++count_[e];
    if (!is_touched_[e]) {
      is_touched_[e] = 1;
      touched_.push_back(e);
    }
  }
  // Koide et al. eq. 9-10: the mean point and the mean covariance of the cube.
  for (const std::uint32_t e : touched_) {
    const double n = static_cast<double>(count_[e]);
    means_[e] = (anchor_ + sum_p_[e] / n).cast<float>();
    covs_[e] = (sum_c_[e] / n).cast<float>();
    is_touched_[e] = 0;
  }
  if (!touched_.empty()) index_stale_ = true;
}

const RegistrationTarget& VoxelGaussians::target() {
  if (means_.empty()) throw InvalidArgument("VoxelGaussians::target: no cube holds a point");
  if (index_stale_) {
    index_.build(means_);
    index_stale_ = false;
  }
  target_ = RegistrationTarget{};
  target_.index = &index_;
  target_.points = means_;
  target_.covariances = covs_;
  target_.min_match_dist = resolution_;
  return target_;
}

}  // namespace rescuemap
