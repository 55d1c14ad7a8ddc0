#pragma once
// nanoflann (Blanco & Rai) KDTreeSingleIndexAdaptor as a peer backend
// ("nanoflann"), in its fastest exact configuration for our queries: tuned leaf
// size, and the maximum distance used to prune from the root (a result set
// whose initial worst distance is max_dist², instead of an unbounded 1-NN).
// Thread safety: nanoflann's queries are const and keep their state on the
// stack, so concurrent queries are safe (the interface's contract holds).

#include <memory>
#include <vector>

#include "rescuemap/search/nn_index.hpp"

namespace rescuemap {

struct NanoflannParams {
  int leaf_size = 10;  // nanoflann leaf_max_size, [1, 256]
  void validate() const;
};

class NanoflannIndex final : public NearestNeighborIndex {
 public:
  explicit NanoflannIndex(NanoflannParams params = {});
  ~NanoflannIndex() override;
  NanoflannIndex(const NanoflannIndex&) = delete;
  NanoflannIndex& operator=(const NanoflannIndex&) = delete;

  std::string name() const override { return "nanoflann"; }
  bool exact() const override { return true; }
  void build(std::span<const Point3f> points) override;  // copies the points
  std::size_t size() const override { return points_.size(); }
  Neighbor nearest(const Point3f& query, float max_dist) const override;
  void knn(const Point3f& query, std::size_t k, float max_dist, std::vector<Neighbor>& out) const override;
  void radius(const Point3f& query, float radius, std::size_t max_results,
              std::vector<Neighbor>& out) const override;
  void nearest_batch(std::span<const Point3f> queries, float max_dist, std::span<Neighbor> out,
                     int threads) const override;

 private:
  struct Impl;
  NanoflannParams params_;
  std::vector<Point3f> points_;
  std::unique_ptr<Impl> impl_;
};

}  // namespace rescuemap
