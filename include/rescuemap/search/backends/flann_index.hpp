#pragma once
// FLANN (Muja & Lowe, Debian libflann-dev 1.9.2) as a peer backend.
//  * "flann": exact, one KDTreeSingleIndex (tuned leaf size); the maximum
//    distance prunes through the result set's initial worst distance.
//  * "flann-rand": approximate, KDTreeIndex with `trees` randomised kd-trees
//    (split axis drawn among the 5 of highest variance) and at most `checks`
//    leaves visited per query. exact() == false: it can miss the true neighbour;
//    bench-nns and the tests report its recall.
// Thread safety: FLANN's findNeighbors() is const and keeps its search state
// per call, so concurrent queries are safe.

#include <memory>
#include <vector>

#include "rescuemap/search/nn_index.hpp"

namespace rescuemap {

struct FlannParams {
  int leaf_size = 10;  // flann: KDTreeSingleIndex leaf_max_size, [1, 256]
  int trees = 4;       // flann-rand: number of randomised trees, [1, 64]
  int checks = 64;     // flann-rand: leaves checked per query, [1, 1e6]
  void validate() const;
};

class FlannIndex final : public NearestNeighborIndex {
 public:
  enum class Kind { kSingle, kRandomized };
  explicit FlannIndex(Kind kind = Kind::kSingle, FlannParams params = {});
  ~FlannIndex() override;
  FlannIndex(const FlannIndex&) = delete;
  FlannIndex& operator=(const FlannIndex&) = delete;

  std::string name() const override { return kind_ == Kind::kSingle ? "flann" : "flann-rand"; }
  bool exact() const override { return kind_ == Kind::kSingle; }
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
  Kind kind_;
  FlannParams params_;
  std::vector<Point3f> points_;
  std::unique_ptr<Impl> impl_;
};

}  // namespace rescuemap
