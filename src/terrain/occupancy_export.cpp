#include "rescuemap/terrain/occupancy_export.hpp"

#include <cmath>
#include <limits>
#include <stdexcept>

#include <octomap/OcTree.h>

#include "rescuemap/core/error.hpp"

namespace rescuemap {

struct OccupancyMap::Impl {
  explicit Impl(const OccupancyMapParams& p) : params(p), tree(p.resolution) {
    tree.setProbHit(p.prob_hit);
    tree.setProbMiss(p.prob_miss);
  }
  OccupancyMapParams params;
  octomap::OcTree tree;
  std::size_t scans = 0, points = 0;
};

void OccupancyMapParams::validate() const {
  require_in_range("octomap.resolution", resolution, 0.005, 10.0);
  require_in_range("octomap.max_range", max_range, 0.0, 1e5);
  if (!(prob_hit > 0.5 && prob_hit < 1.0)) throw InvalidArgument("octomap.prob_hit must be in (0.5, 1)");
  if (!(prob_miss > 0.0 && prob_miss < 0.5)) throw InvalidArgument("octomap.prob_miss must be in (0, 0.5)");
}

OccupancyMap::OccupancyMap(OccupancyMapParams params) {
  params.validate();
  impl_ = std::make_unique<Impl>(params);
}
OccupancyMap::~OccupancyMap() = default;
OccupancyMap::OccupancyMap(OccupancyMap&&) noexcept = default;
OccupancyMap& OccupancyMap::operator=(OccupancyMap&&) noexcept = default;

void OccupancyMap::insert_scan(std::span<const Point3f> points, const Eigen::Vector3d& origin) {
  if (!origin.allFinite()) throw InvalidArgument("octomap: the sensor origin must be finite");
  octomap::Pointcloud cloud;
  cloud.reserve(points.size());
  for (const Point3f& p : points)
    if (p.allFinite()) cloud.push_back(p.x(), p.y(), p.z());
  // discretize = true: one update per end voxel instead of per point
  // (OcTree::computeDiscreteUpdate), the same map for dense scans, much faster.
  const double max_range = impl_->params.max_range > 0.0 ? impl_->params.max_range : -1.0;
  impl_->tree.insertPointCloud(cloud, octomap::point3d(static_cast<float>(origin.x()), static_cast<float>(origin.y()),
                                                       static_cast<float>(origin.z())),
                               max_range, false, true);
  ++impl_->scans;
  impl_->points += cloud.size();
}

void OccupancyMap::insert_points(std::span<const Point3f> points) {
  for (const Point3f& p : points)
    if (p.allFinite()) {
      impl_->tree.updateNode(octomap::point3d(p.x(), p.y(), p.z()), true, true);
      ++impl_->points;
    }
  impl_->tree.updateInnerOccupancy();
}

OccupancySummary OccupancyMap::summary() const {
  OccupancySummary s;
  s.scans = impl_->scans;
  s.points = impl_->points;
  const octomap::OcTree& t = impl_->tree;
  for (auto it = t.begin_leafs(), end = t.end_leafs(); it != end; ++it) {
    ++s.leaves;
    const double v = std::pow(it.getSize(), 3);
    if (t.isNodeOccupied(*it)) {
      ++s.occupied_leaves;
      s.volume_occupied_m3 += v;
    } else {
      ++s.free_leaves;
      s.volume_free_m3 += v;
    }
  }
  return s;
}

double OccupancyMap::occupancy(const Eigen::Vector3d& p) const {
  const octomap::OcTreeNode* n = impl_->tree.search(p.x(), p.y(), p.z());
  return n == nullptr ? std::numeric_limits<double>::quiet_NaN() : n->getOccupancy();
}

void OccupancyMap::write_binary(const std::filesystem::path& path) const {
  // writeBinary() prunes the tree, so it runs on a copy to keep this const.
  octomap::OcTree copy(impl_->tree);
  if (!copy.writeBinary(path.string())) throw std::runtime_error("cannot write the OctoMap " + path.string());
}

void OccupancyMap::write_full(const std::filesystem::path& path) const {
  if (!impl_->tree.write(path.string())) throw std::runtime_error("cannot write the OctoMap " + path.string());
}

}  // namespace rescuemap
