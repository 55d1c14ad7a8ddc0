#pragma once
// The target of voxelised GICP (VGICP; Koide, Yokozuka, Oishi & Banno, "Voxelized
// GICP for fast and accurate 3D point cloud registration", ICRA 2021, §III): space
// cut into cubes of edge `resolution`, one Gaussian per occupied cube, fused from
// the points that fell into it and their own GICP covariances,
//   μ_v = (1/N) Σ p_i,   C_v = (1/N) Σ C_i          (Koide et al. eq. 9-10),
// i.e. the mean of the per-point distributions rather than the scatter of the cube's
// points (NDT's), so a cube holding two or three points of one surface still gets a
// plane-like covariance. A source point is then matched with a cube's distribution
// instead of one point: the target holds far fewer entries than points, the cubes
// absorb new points in O(1) each (a growing map never recomputes a neighbourhood),
// and the residual μ_v − T·a is averaged over the cube's points.
//
// Correspondences: Koide et al. look up the cube that contains T·a (DIRECT1) or its
// neighbours (DIRECT7); here every query takes the nearest cube mean through a
// kd-tree over the means (exact, warm-started like any other ICP target), which on
// a CPU costs about what the hash lookups do and needs no neighbour-cube rule. The
// ICP loop uses a correspondence distance of at least `resolution` against this
// target (RegistrationTarget::min_match_dist): a mean can lie up to a cube's
// half-diagonal off the surface point a source point sees.
//
// Not thread-safe while adding; target() is valid until the next add() or clear().

#include <cstdint>
#include <span>
#include <unordered_map>
#include <vector>

#include <Eigen/Core>

#include "rescuemap/core/point_cloud.hpp"
#include "rescuemap/core/voxel_key.hpp"
#include "rescuemap/icp/covariances.hpp"
#include "rescuemap/icp/icp.hpp"
#include "rescuemap/search/kdtree.hpp"

namespace rescuemap {

// IcpParams::vgicp_resolution's derived value: the median distance of the points to
// their k-th nearest neighbour (itself counted), over at most 1000 evenly spaced
// points, so a cube spans about the neighbourhood each covariance was estimated from.
// `index` must be built over `points`; throws InvalidArgument for fewer than 2 points.
double vgicp_resolution_for(std::span<const Point3f> points, const NearestNeighborIndex& index, int k);

// The cube edge a VGICP registration onto `points` uses: IcpParams::vgicp_resolution when
// set (> 0), else vgicp_resolution_for(points, index, covariance.k). The one rule for
// icp(), the scan-target cache and the mapper's map cubes.
double vgicp_resolution(const IcpParams& params, std::span<const Point3f> points, const NearestNeighborIndex& index);

class VoxelGaussians {
 public:
  // resolution: cube edge in m, (0, 1e6]; throws InvalidArgument otherwise.
  explicit VoxelGaussians(double resolution);

  double resolution() const { return resolution_; }
  // Adds points with one covariance each (the same frame); non-finite points are
  // skipped. Throws InvalidArgument when the counts differ.
  void add(std::span<const Point3f> points, std::span<const Covariance3f> covariances);
  void clear();

  std::size_t size() const { return count_.size(); }  // occupied cubes
  std::span<const Point3f> means() const { return means_; }            // per cube, in order of first occupation
  std::span<const Covariance3f> covariances() const { return covs_; }  // per cube, fused as above
  std::span<const std::uint32_t> counts() const { return count_; }

  // The registration target over the cubes: points = means, covariances = the fused
  // ones, index = a kd-tree over the means (rebuilt here when the cubes changed),
  // min_match_dist = resolution.
  const RegistrationTarget& target();

 private:
  double resolution_;
  double inv_resolution_;
  std::unordered_map<VoxelCoord, std::uint32_t, VoxelCoordHash> cube_;  // cube -> entry
  std::vector<Eigen::Vector3d> sum_p_;                                  // per entry, relative to anchor_
  std::vector<Eigen::Matrix3d> sum_c_;
  std::vector<std::uint32_t> count_;
  std::vector<std::uint32_t> touched_;  // scratch: entries an add() changed
  Eigen::Vector3d anchor_ = Eigen::Vector3d::Zero();  // first point, keeps the sums small
  bool anchored_ = false;
  std::vector<Point3f> means_;
  std::vector<Covariance3f> covs_;
  std::vector<char> is_touched_;  // per entry, during add()
  KdTree index_;
  bool index_stale_ = true;
  RegistrationTarget target_;
};

}  // namespace rescuemap
