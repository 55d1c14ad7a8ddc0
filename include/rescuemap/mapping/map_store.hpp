#pragma once
// The map a Mapper registers against and builds: the merged points (a sparse
// point map bounding the density, Holz & Behnke 2010, or every point), the
// nearest-neighbour index over them (the search layer's IncrementalIndex, which
// grows with each merge, or any backend rebuilt when a merge made it stale), and
// the per-point attributes a minimiser needs of its target (normals for
// point-to-plane, covariances for GICP), kept until the next merge so that the
// registrations between two merges (yaw hypotheses, loop checks) share them.
//
// GICP's covariances can instead be kept per map point (MapStoreParams::covariances):
// each merged point brings the covariance its own scan gave it, rotated into the map
// (C_map = R C_scan Rᵀ), as small_gicp's incremental maps do (Koide et al. 2021), so no
// registration estimates the map's covariances again. A point's covariance then comes
// from its own scan's neighbourhood, not from the merged map's: the map's neighbours of
// one place can come from scans whose registrations disagree by centimetres, which
// would thicken the modelled surface.
//
// For VGICP (MapStoreParams::vgicp_resolution > 0) the store also keeps the map's
// voxel distributions (voxel_gaussians.hpp), which absorb each merge's points and
// covariances: the target is the cubes, whose kd-tree over the means is rebuilt after
// a merge; a crop is not needed (the cubes are far fewer than the points).

#include <cstdint>
#include <future>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "rescuemap/core/point_cloud.hpp"
#include "rescuemap/core/transform.hpp"
#include "rescuemap/icp/covariances.hpp"
#include "rescuemap/icp/icp.hpp"
#include "rescuemap/icp/icp_params.hpp"
#include "rescuemap/icp/target_features.hpp"
#include "rescuemap/icp/voxel_gaussians.hpp"
#include "rescuemap/mapping/sparse_point_map.hpp"
#include "rescuemap/search/factory.hpp"
#include "rescuemap/search/incremental_index.hpp"
#include "rescuemap/search/nn_index.hpp"

namespace rescuemap {

struct MapStoreParams {
  bool sparse = true;              // bound the density (SparsePointMap), else keep every merged point
  double sparse_min_dist = 0.01;   // m, the sparse map's d_min
  bool indexed = true;             // keep an index for registrations against the map (metascan)
  std::string backend = "incremental";  // "incremental", or a search factory name rebuilt when stale
  SearchParams search;             // the index's settings (leaf size, ...; MapperParams::search)
  int threads = 1;                 // sparse-map insertion
  bool covariances = false;        // keep one GICP covariance per point (merge() is then given them)
  double vgicp_resolution = 0.0;   // m, > 0 (with covariances): keep VGICP's cubes of this edge too
  bool operator==(const MapStoreParams&) const = default;
};

class MapStore {
 public:
  // Throws InvalidArgument for an unknown backend name (the factory lists the known ones)
  // and for search settings out of range; builds nothing yet.
  explicit MapStore(MapStoreParams params);
  MapStore(MapStore&&) noexcept;
  MapStore& operator=(MapStore&&) noexcept;
  ~MapStore();

  // Empties the map and its index, keeping the index object (a rebuild after a loop
  // closure merges every scan again into the same store).
  void clear();
  const MapStoreParams& params() const { return params_; }
  // Adds points (map frame) of scan `owner` (>= 0); returns those that joined the map
  // (all, or what the sparse map kept). Each kept point remembers its owner, and with
  // params.covariances its covariance (map frame, one per point of points_map; throws
  // InvalidArgument when the counts differ).
  std::span<const Point3f> merge(std::span<const Point3f> points_map, int owner,
                                 std::span<const Covariance3f> covariances_map = {});
  // Moves every point with the correction of the scan it came from,
  //   p ← D[owner] · p,   D[k] = T_map_k(new) · T_map_k(old)⁻¹,
  // after a loop closure changed the poses: O(points), where re-merging every scan
  // costs the sparse map's density test for each of their points again (most of a
  // closure's time on a long run). The density bound is not re-applied: where the
  // correction brings two visits of a place together, both keep their points until a
  // full rebuild (the mapper's finish()); later merges are tested against all of them.
  // Kept covariances turn with their points (C ← R C Rᵀ).
  // The sparse map's cell table is refilled with the moved points beside the caller (a
  // thread of its own; 40-50 ms for 700k points on hannover1 000-214, the larger part of a
  // closure's stall): points(), target() and every reader see the moved points at once
  // (from a copy the refill reads too), and the next merge, move or clear waits for it.
  // Throws InvalidArgument when an owner has no correction or one is not finite.
  void move_points(std::span<const Transform> correction_by_owner);
  std::span<const Point3f> points() const;
  std::span<const std::int32_t> owners() const { return owners_; }  // per point of points()
  // Per point of points() with params.covariances, else empty.
  std::span<const Covariance3f> covariances() const { return covariances_; }
  // Points the index answers for (0 until the first merge): what a registration can match.
  std::size_t size() const;
  std::uint64_t version() const { return version_; }  // bumps with every change

  // The registration target over the map for `icp`'s minimiser: index, points and the
  // features it needs, valid until the next merge or clear. Requires params.indexed.
  const RegistrationTarget& target(const IcpParams& icp);
  // The same over the map points within `radius` of `centre` (map frame, m) only, valid
  // until the next target() call, merge or clear: a registration whose correspondences
  // can only come from inside that ball (MetascanStrategy's crop) builds its index over
  // those instead of the whole map. With the incremental index, which is not rebuilt, or
  // a ball that holds every point (or none), this is target(icp). Features (normals,
  // covariances) are computed from the cropped points: a point near the ball's surface
  // can miss neighbours (not so the kept covariances of params.covariances, which the
  // crop carries along). A ball inside the last one, on the unchanged map, reuses the
  // last cropped target.
  const RegistrationTarget& target(const IcpParams& icp, const Eigen::Vector3d& centre, double radius);
  // Points in the last cropped target (0 before the first).
  std::size_t cropped_size() const { return crop_.size(); }

 private:
  // The target's features for `icp`: the kept covariances `kept` (per point of t.points)
  // for GICP with params.covariances, else estimated into features_.
  void attach_features(RegistrationTarget& t, std::span<const Covariance3f> kept, const IcpParams& icp);
  // Waits for a running refill of the sparse map (move_points) and takes the map back;
  // the moved copy is dropped, and what was built over it (the index) is stale. Rethrows
  // what the refill threw, after emptying the store.
  void settle();
  MapStoreParams params_;
  // While refill_ runs: the moved points, which points() returns and the refill reads
  // (shared with it); the refill owns the sparse map meanwhile (sparse_ is empty) and
  // gives it back to settle().
  std::shared_ptr<const std::vector<Point3f>> moved_;
  std::future<SparsePointMap> refill_;
  std::optional<SparsePointMap> sparse_;
  std::vector<Point3f> dense_;
  std::vector<std::int32_t> owners_;  // scan index per point of points()
  std::vector<Covariance3f> covariances_;  // per point of points(), params.covariances only
  std::vector<std::uint32_t> joined_;      // scratch: which merged points the sparse map kept
  std::optional<VoxelGaussians> cubes_;    // params.vgicp_resolution > 0: VGICP's target
  std::optional<IncrementalIndex> incremental_;
  std::unique_ptr<NearestNeighborIndex> rebuilt_;
  bool rebuilt_stale_ = true;
  std::uint64_t version_ = 0;
  // The target of the current version, for one minimiser.
  RegistrationTarget target_;
  TargetFeatures features_;
  std::uint64_t target_version_ = ~std::uint64_t{0};
  MinimizerKind target_minimizer_ = MinimizerKind::kSvd;
  // The cropped target's points (kept for their capacity) and target; rebuilt_ indexes
  // them after a cropped target() (rebuilt_stale_ says so).
  std::vector<Point3f> crop_;
  std::vector<Covariance3f> crop_covariances_;  // the kept covariances of crop_ (params.covariances)
  RegistrationTarget crop_target_;
  Eigen::Vector3d crop_centre_ = Eigen::Vector3d::Zero();
  double crop_radius_ = -1.0;                       // < 0: no cropped target
  std::uint64_t crop_version_ = ~std::uint64_t{0};
  MinimizerKind crop_minimizer_ = MinimizerKind::kSvd;
};

// The target features of one scan's points (pairwise: the partner scan), with its index,
// kept while the same scan and minimiser are asked for again. Covariances given for GICP
// (one per point, the scan's cached ones) are used as they are instead of estimated.
// For VGICP the scan's cubes are kept too (icp() would fuse them again on every call,
// e.g. for each yaw hypothesis and the crop's fallback): the target returned is theirs.
class ScanTargetCache {
 public:
  ScanTargetCache(std::string backend, SearchParams search) : backend_(std::move(backend)), search_(search) {}
  const RegistrationTarget& target(int scan, std::span<const Point3f> points, const IcpParams& icp,
                                   std::span<const Covariance3f> covariances = {});

 private:
  std::string backend_;
  SearchParams search_;
  int scan_ = -1;
  std::unique_ptr<NearestNeighborIndex> index_;
  TargetFeatures features_;
  RegistrationTarget target_;
  bool have_features_ = false;
  MinimizerKind minimizer_ = MinimizerKind::kSvd;
  // VGICP: the cubes of scan cubes_scan_, for IcpParams::vgicp_resolution cubes_param_
  // (0 = derived) and covariances given (or estimated) as cubes_given_.
  std::optional<VoxelGaussians> cubes_;
  int cubes_scan_ = -1;
  double cubes_param_ = -1.0;
  int cubes_k_ = 0;
  bool cubes_given_ = false;
  RegistrationTarget cube_target_;
};

}  // namespace rescuemap
