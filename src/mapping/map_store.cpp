#include "rescuemap/mapping/map_store.hpp"

#include <cmath>
#include <string>
#include <utility>

#include "rescuemap/core/error.hpp"
#include "rescuemap/core/parallel.hpp"
#include "rescuemap/search/factory.hpp"

namespace rescuemap {

MapStore::MapStore(MapStoreParams params) : params_(std::move(params)) {
  // Fail early on an unknown backend name or bad settings, without building an index.
  params_.search.validate();
  if (params_.vgicp_resolution > 0.0 && !params_.covariances)
    throw InvalidArgument("MapStore: vgicp_resolution needs covariances (the cubes fuse the points' covariances)");
  if (params_.vgicp_resolution > 0.0) cubes_.emplace(params_.vgicp_resolution);
  if (params_.indexed) require_nn_backend(params_.backend);
  clear();
}
MapStore::MapStore(MapStore&&) noexcept = default;
MapStore& MapStore::operator=(MapStore&&) noexcept = default;
MapStore::~MapStore() = default;

void MapStore::settle() {
  if (!refill_.valid()) return;
  // The moved copy goes, and an index or target built over it is stale.
  moved_.reset();
  rebuilt_stale_ = true;
  ++version_;
  try {
    sparse_.emplace(refill_.get());
  } catch (...) {
    // The refill (out of memory) took the sparse map with it: an empty store, not one
    // whose owners no longer match its points.
    clear();
    throw;
  }
}

void MapStore::clear() {
  settle();
  dense_.clear();
  owners_.clear();
  covariances_.clear();
  if (cubes_) cubes_->clear();
  sparse_.reset();
  if (params_.sparse) sparse_.emplace(params_.sparse_min_dist);
  rebuilt_stale_ = true;  // the next target() builds the (kept) index over the new points
  if (params_.indexed) {
    if (params_.backend == "incremental") {
      if (incremental_)
        incremental_->clear();
      else
        incremental_.emplace(incremental_index_params(params_.search));
    } else if (!rebuilt_) {
      rebuilt_ = make_nn_index(params_.backend, params_.search);
    }
  }
  ++version_;
}

std::span<const Point3f> MapStore::merge(std::span<const Point3f> points_map, int owner,
                                         std::span<const Covariance3f> covariances_map) {
  if (owner < 0) throw InvalidArgument("MapStore::merge: owner " + std::to_string(owner) + " < 0");
  if (params_.covariances && covariances_map.size() != points_map.size())
    throw InvalidArgument("MapStore::merge: " + std::to_string(covariances_map.size()) + " covariances for " +
                          std::to_string(points_map.size()) + " points");
  settle();
  std::span<const Point3f> added;
  if (sparse_) {
    const SparseInsertResult r =
        sparse_->insert(points_map, params_.threads, params_.covariances ? &joined_ : nullptr);
    added = sparse_->points().subspan(r.first_index, r.added);
    if (params_.covariances)
      for (const std::uint32_t k : joined_) covariances_.push_back(covariances_map[k]);
    if (cubes_ && !added.empty())
      cubes_->add(added, std::span<const Covariance3f>(covariances_).subspan(covariances_.size() - added.size()));
  } else {
    const std::size_t first = dense_.size();
    dense_.insert(dense_.end(), points_map.begin(), points_map.end());
    added = std::span<const Point3f>(dense_).subspan(first);
    if (params_.covariances) covariances_.insert(covariances_.end(), covariances_map.begin(), covariances_map.end());
    if (cubes_) cubes_->add(added, covariances_map);
  }
  owners_.insert(owners_.end(), added.size(), owner);
  if (!added.empty()) {
    if (incremental_) incremental_->add(added);
    rebuilt_stale_ = true;
    ++version_;
  }
  return added;
}

void MapStore::move_points(std::span<const Transform> correction_by_owner) {
  settle();
  std::vector<Eigen::Matrix3f> R(correction_by_owner.size());
  std::vector<Eigen::Vector3f> t(correction_by_owner.size());
  for (std::size_t k = 0; k < correction_by_owner.size(); ++k) {
    if (!correction_by_owner[k].matrix().allFinite())
      throw InvalidArgument("MapStore::move_points: the correction of scan " + std::to_string(k) + " is not finite");
    R[k] = correction_by_owner[k].linear().cast<float>();
    t[k] = correction_by_owner[k].translation().cast<float>();
  }
  for (const int owner : owners_)  // checked before anything moves: a refused call changes nothing
    if (static_cast<std::size_t>(owner) >= R.size())
      throw InvalidArgument("MapStore::move_points: no correction for scan " + std::to_string(owner) + " (" +
                            std::to_string(R.size()) + " given)");
  const std::span<const Point3f> old = points();
  std::vector<Point3f> moved(old.size());
  // In the caller's thread (the mapper's, during a closure): parallel blocks, each
  // writing only its own points and covariances.
  for_each_range(params_.threads, old.size(), 1 << 15, [&](std::size_t begin, std::size_t end) {
    for (std::size_t k = begin; k < end; ++k) {
      const auto o = static_cast<std::size_t>(owners_[k]);
      moved[k] = R[o] * old[k] + t[o];
      if (params_.covariances) covariances_[k] = rotate_covariance(R[o], covariances_[k]);
    }
  });
  if (sparse_) {
    // The table refilled with the moved points, in the same order and in the memory it
    // holds (owners_ stays aligned: every moved point is finite, so all are kept). A
    // fresh table, grown by doubling in fresh pages, took 44 ms for 271k points on
    // hannover1 000-214, most of a closure's stall. The refill runs beside the caller (the
    // mapper's next registration reads the moved copy meanwhile): the task owns the map
    // until settle() and shares the copy, so a store moved or destroyed meanwhile frees
    // nothing it reads (and the future's destructor waits for it, std::async).
    auto copy = std::make_shared<const std::vector<Point3f>>(std::move(moved));
    moved_ = copy;
    refill_ = std::async(std::launch::async, [map = std::move(*sparse_), copy]() mutable {
      map.replace_unchecked(*copy);
      return std::move(map);
    });
    sparse_.reset();
  } else {
    dense_ = std::move(moved);
  }
  if (incremental_) {
    incremental_->clear();
    if (!points().empty()) incremental_->add(points());
  }
  if (cubes_) {
    cubes_->clear();
    cubes_->add(points(), covariances_);
  }
  rebuilt_stale_ = true;
  ++version_;
}

std::span<const Point3f> MapStore::points() const {
  if (refill_.valid()) return *moved_;
  if (sparse_) return sparse_->points();
  return dense_;
}

std::size_t MapStore::size() const {
  if (incremental_) return incremental_->size();
  return points().size();
}

const RegistrationTarget& MapStore::target(const IcpParams& icp) {
  if (!params_.indexed) throw std::logic_error("MapStore::target: the store keeps no index");
  if (cubes_ && icp.minimizer == MinimizerKind::kVgicp) return cubes_->target();
  if (target_version_ == version_ && target_minimizer_ == icp.minimizer) return target_;
  crop_version_ = ~std::uint64_t{0};  // the index and features_ are about to cover the whole map
  RegistrationTarget t;
  if (incremental_) {
    t.index = &*incremental_;
    t.points = incremental_->points();
  } else {
    if (rebuilt_stale_) {
      rebuilt_->build(points());
      rebuilt_stale_ = false;
    }
    t.index = rebuilt_.get();
    t.points = points();
  }
  attach_features(t, covariances_, icp);
  target_ = t;
  target_version_ = version_;
  target_minimizer_ = icp.minimizer;
  return target_;
}

const RegistrationTarget& MapStore::target(const IcpParams& icp, const Eigen::Vector3d& centre, double radius) {
  if (!params_.indexed) throw std::logic_error("MapStore::target: the store keeps no index");
  if (incremental_ || (cubes_ && icp.minimizer == MinimizerKind::kVgicp)) return target(icp);
  if (!std::isfinite(radius) || radius < 0.0 || !centre.allFinite())
    throw InvalidArgument("MapStore::target: the crop ball is not finite and non-negative");
  if (crop_version_ == version_ && crop_minimizer_ == icp.minimizer && crop_radius_ >= 0.0 &&
      (centre - crop_centre_).norm() + radius <= crop_radius_)
    return crop_target_;
  const std::span<const Point3f> all = points();
  const Eigen::Vector3f c = centre.cast<float>();
  const float r2 = static_cast<float>(radius * radius);
  crop_.clear();
  crop_covariances_.clear();
  const bool keep_covs = params_.covariances && uses_covariances(icp.minimizer);
  for (std::size_t k = 0; k < all.size(); ++k)
    if ((all[k] - c).squaredNorm() <= r2) {
      crop_.push_back(all[k]);
      if (keep_covs) crop_covariances_.push_back(covariances_[k]);
    }
  if (crop_.empty() || crop_.size() == all.size()) return target(icp);  // empty: fails alike, whole map
  rebuilt_->build(crop_);
  rebuilt_stale_ = true;                     // the index no longer covers the whole map
  target_version_ = ~std::uint64_t{0};       // nor does target_
  RegistrationTarget t;
  t.index = rebuilt_.get();
  t.points = crop_;
  attach_features(t, crop_covariances_, icp);
  crop_target_ = t;
  crop_centre_ = centre;
  crop_radius_ = radius;
  crop_version_ = version_;
  crop_minimizer_ = icp.minimizer;
  return crop_target_;
}

void MapStore::attach_features(RegistrationTarget& t, std::span<const Covariance3f> kept, const IcpParams& icp) {
  if (params_.covariances && uses_covariances(icp.minimizer)) {
    features_ = TargetFeatures{};  // the kept covariances, nothing estimated
    t.covariances = kept;
    return;
  }
  features_ = target_features(t.points, icp);  // normals / covariances, or nothing
  features_.attach(t);
}

const RegistrationTarget& ScanTargetCache::target(int scan, std::span<const Point3f> points, const IcpParams& icp,
                                                  std::span<const Covariance3f> covariances) {
  if (scan != scan_ || !index_) {
    index_ = make_nn_index(backend_, search_);
    index_->build(points);
    scan_ = scan;
    have_features_ = false;
  }
  const bool given = uses_covariances(icp.minimizer) && covariances.size() == points.size() && !points.empty();
  if (!given && (!have_features_ || minimizer_ != icp.minimizer)) {
    features_ = target_features(points, icp);
    minimizer_ = icp.minimizer;
    have_features_ = true;
  }
  target_ = RegistrationTarget{};
  target_.index = index_.get();
  target_.points = points;
  features_.attach(target_);
  if (given) target_.covariances = covariances;
  if (icp.minimizer != MinimizerKind::kVgicp || points.empty()) return target_;
  if (!cubes_ || cubes_scan_ != scan || cubes_param_ != icp.vgicp_resolution || cubes_k_ != icp.covariance.k ||
      cubes_given_ != given) {
    // The same cubes icp() builds for a target of points (icp.cpp), once per scan.
    cubes_.emplace(vgicp_resolution(icp, points, *index_));
    cubes_->add(points, target_.covariances);
    cubes_scan_ = scan;
    cubes_param_ = icp.vgicp_resolution;
    cubes_k_ = icp.covariance.k;
    cubes_given_ = given;
  }
  cube_target_ = cubes_->target();
  cube_target_.origin = target_.origin;
  return cube_target_;
}

}  // namespace rescuemap
