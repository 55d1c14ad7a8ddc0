#pragma once
// The reference backend: a linear scan over all points. Exact by construction;
// the oracle every other backend is tested against.

#include <vector>

#include "rescuemap/search/nn_index.hpp"

namespace rescuemap {

class BruteForceIndex final : public NearestNeighborIndex {
 public:
  std::string name() const override { return "brute"; }
  bool exact() const override { return true; }
  void build(std::span<const Point3f> points) override;
  std::size_t size() const override { return points_.size(); }
  Neighbor nearest(const Point3f& query, float max_dist) const override;
  void knn(const Point3f& query, std::size_t k, float max_dist, std::vector<Neighbor>& out) const override;
  void radius(const Point3f& query, float radius, std::size_t max_results,
              std::vector<Neighbor>& out) const override;

 private:
  void check_query(const Point3f& q) const;
  std::vector<Point3f> points_;
  bool built_ = false;
};

}  // namespace rescuemap
