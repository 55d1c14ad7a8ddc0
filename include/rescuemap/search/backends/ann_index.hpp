#pragma once
// ANN (Mount & Arya, Debian libann-dev 1.1.2) as a peer backend: "ann" is
// ANNkd_tree, "ann-bd" ANNbd_tree (box decomposition with shrinking, robust for
// clustered points). ANN stores double coordinates (converted on build). The
// maximum distance prunes through annkFRSearch (fixed-radius k-NN).
//
// Thread safety: ANN's search keeps its state in file-static globals
// (ANNkdQ, ANNkdFRSqRad, ANNkdPointMK, ANNptsVisited, ... in kd_search.cpp and
// kd_fix_rad_search.cpp), so two concurrent queries on ANY ANN tree corrupt each
// other. Every query here takes one process-wide mutex, and nearest_batch runs
// single-threaded whatever `threads` says. This is the one exception to the
// interface's "concurrent const queries" contract being lock-free; results stay
// correct.

#include <memory>
#include <vector>

#include "rescuemap/search/nn_index.hpp"

namespace rescuemap {

struct AnnParams {
  int bucket_size = 4;  // ANN bucket size (points per leaf), [1, 256]
  void validate() const;
};

class AnnIndex final : public NearestNeighborIndex {
 public:
  enum class Kind { kKdTree, kBdTree };
  explicit AnnIndex(Kind kind = Kind::kKdTree, AnnParams params = {});
  ~AnnIndex() override;
  AnnIndex(const AnnIndex&) = delete;
  AnnIndex& operator=(const AnnIndex&) = delete;

  std::string name() const override { return kind_ == Kind::kKdTree ? "ann" : "ann-bd"; }
  bool exact() const override { return true; }
  void build(std::span<const Point3f> points) override;  // copies the points (as double)
  std::size_t size() const override { return points_.size(); }
  Neighbor nearest(const Point3f& query, float max_dist) const override;
  void knn(const Point3f& query, std::size_t k, float max_dist, std::vector<Neighbor>& out) const override;
  void radius(const Point3f& query, float radius, std::size_t max_results,
              std::vector<Neighbor>& out) const override;
  // Serial whatever `threads` is (see the thread-safety note above).
  void nearest_batch(std::span<const Point3f> queries, float max_dist, std::span<Neighbor> out,
                     int threads) const override;

 private:
  struct Impl;
  Kind kind_;
  AnnParams params_;
  std::vector<Point3f> points_;
  std::unique_ptr<Impl> impl_;
};

}  // namespace rescuemap
