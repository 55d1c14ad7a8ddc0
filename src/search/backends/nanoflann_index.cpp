#include "rescuemap/search/backends/nanoflann_index.hpp"

// GCC 12's -Wnull-dereference fires inside the library's own inlined templates
// (allocator paths it cannot prove non-null); off for this file only.
#pragma GCC diagnostic ignored "-Wnull-dereference"

#include <algorithm>
#include <cmath>
#include <limits>

#include <nanoflann.hpp>

#include "rescuemap/core/error.hpp"
#include "rescuemap/core/parallel.hpp"
#include "rescuemap/search/detail/checks.hpp"
#include "rescuemap/search/distance.hpp"

namespace rescuemap {

namespace {
struct NanoflannCloud {
  const std::vector<Point3f>* pts;
  std::size_t kdtree_get_point_count() const { return pts->size(); }
  float kdtree_get_pt(std::size_t i, std::size_t d) const { return (*pts)[i][static_cast<Eigen::Index>(d)]; }
  template <class BBox>
  bool kdtree_get_bbox(BBox&) const {
    return false;
  }
};
using Tree = nanoflann::KDTreeSingleIndexAdaptor<nanoflann::L2_Simple_Adaptor<float, NanoflannCloud>, NanoflannCloud, 3,
                                                 std::uint32_t>;

// 1-NN with an initial bound: nanoflann prunes with worstDist() from the root.
// nanoflann tests dist < worstDist(), so the bound is one ulp above max_dist²
// to keep "within" inclusive.
class NanoflannNearest {
 public:
  explicit NanoflannNearest(float limit) : worst_(detail::inclusive_bound<float>(limit)) {}
  // nanoflann reads worstDist() once per leaf, so a later point of the same
  // leaf can arrive that is worse than one just added: compare again.
  bool addPoint(float dist, std::uint32_t index) {
    if (dist < worst_) {
      worst_ = dist;
      index_ = index;
    }
    return true;
  }
  float worstDist() const { return worst_; }
  bool full() const { return true; }
  std::uint32_t index() const { return index_; }

 private:
  float worst_;
  std::uint32_t index_ = Neighbor::kNone;
};

// k best within a bound (sorted insertion; k is small for ICP use).
class NanoflannKnn {
 public:
  NanoflannKnn(std::size_t k, float limit, std::vector<std::pair<float, std::uint32_t>>& out)
      : k_(k), limit_(detail::inclusive_bound<float>(limit)), out_(out) {
    out_.clear();
  }
  bool addPoint(float dist, std::uint32_t index) {
    if (!(dist < worstDist())) return true;  // see NanoflannNearest
    if (out_.size() == k_) out_.pop_back();
    auto it = std::upper_bound(out_.begin(), out_.end(), dist,
                               [](float v, const std::pair<float, std::uint32_t>& e) { return v < e.first; });
    out_.insert(it, {dist, index});
    return true;
  }
  float worstDist() const { return out_.size() == k_ ? out_.back().first : limit_; }
  bool full() const { return true; }

 private:
  std::size_t k_;
  float limit_;
  std::vector<std::pair<float, std::uint32_t>>& out_;
};
}  // namespace

struct NanoflannIndex::Impl {
  NanoflannCloud adaptor;
  Tree tree;
  Impl(const std::vector<Point3f>* pts, int leaf)
      : adaptor{pts}, tree(3, adaptor, nanoflann::KDTreeSingleIndexAdaptorParams(static_cast<std::size_t>(leaf))) {}
};

void NanoflannParams::validate() const { require_in_range("nanoflann.leaf_size", leaf_size, 1, 256); }

NanoflannIndex::NanoflannIndex(NanoflannParams params) : params_(params) { params_.validate(); }
NanoflannIndex::~NanoflannIndex() = default;

void NanoflannIndex::build(std::span<const Point3f> points) {
  detail::check_build_input("nanoflann", points);
  impl_.reset();
  points_.assign(points.begin(), points.end());
  impl_ = std::make_unique<Impl>(&points_, params_.leaf_size);  // the constructor builds the tree
}

Neighbor NanoflannIndex::nearest(const Point3f& query, float max_dist) const {
  detail::check_query("nanoflann", impl_ != nullptr, query);
  detail::check_distance("nanoflann", "max_dist", max_dist);
  const float limit = squared_limit(max_dist);
  NanoflannNearest result(limit);
  impl_->tree.findNeighbors(result, query.data(), nanoflann::SearchParams());
  if (result.index() == Neighbor::kNone) return Neighbor{};
  const float d = squared_distance(query, points_[result.index()]);
  if (!(d <= limit)) return Neighbor{};
  return Neighbor{result.index(), d};
}

void NanoflannIndex::knn(const Point3f& query, std::size_t k, float max_dist, std::vector<Neighbor>& out) const {
  detail::check_query("nanoflann", impl_ != nullptr, query);
  detail::check_distance("nanoflann", "max_dist", max_dist);
  out.clear();
  if (k == 0) return;
  const float limit = squared_limit(max_dist);
  std::vector<std::pair<float, std::uint32_t>> found;
  if (k >= points_.size()) {
    std::vector<std::pair<std::uint32_t, float>> all;
    nanoflann::RadiusResultSet<float, std::uint32_t> rs(detail::inclusive_bound<float>(limit),
                                                         all);
    impl_->tree.findNeighbors(rs, query.data(), nanoflann::SearchParams());
    for (const auto& [i, d] : all) found.emplace_back(d, i);
  } else {
    NanoflannKnn rs(k, limit, found);
    impl_->tree.findNeighbors(rs, query.data(), nanoflann::SearchParams());
  }
  for (const auto& [dn, i] : found) {
    const float d = squared_distance(query, points_[i]);
    if (d <= limit) out.push_back(Neighbor{i, d});
  }
  std::sort(out.begin(), out.end(), [](const Neighbor& a, const Neighbor& b) { return a.sq_dist < b.sq_dist; });
}

void NanoflannIndex::radius(const Point3f& query, float r, std::size_t max_results, std::vector<Neighbor>& out) const {
  detail::check_distance("nanoflann", "radius", r);
  knn(query, max_results == 0 ? points_.size() : max_results, r, out);
}

void NanoflannIndex::nearest_batch(std::span<const Point3f> queries, float max_dist, std::span<Neighbor> out,
                                   int threads) const {
  detail::check_batch(queries.size(), out.size(), threads);
  auto run = [&](std::size_t b, std::size_t e) {
    for (std::size_t i = b; i < e; ++i) out[i] = nearest(queries[i], max_dist);
  };
  for_each_range(threads, queries.size(), 256, run);
}

}  // namespace rescuemap
