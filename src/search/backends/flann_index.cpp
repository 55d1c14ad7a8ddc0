#include "rescuemap/search/backends/flann_index.hpp"

// GCC 12's -Wnull-dereference fires inside the library's own inlined templates
// (allocator paths it cannot prove non-null); off for this file only.
#pragma GCC diagnostic ignored "-Wnull-dereference"

#include <algorithm>
#include <cmath>
#include <limits>

#include <flann/flann.hpp>

#include "rescuemap/core/error.hpp"
#include "rescuemap/core/parallel.hpp"
#include "rescuemap/search/detail/checks.hpp"
#include "rescuemap/search/distance.hpp"

namespace rescuemap {

namespace {
using FlannDist = flann::L2_Simple<float>;  // squared L2

// 1-NN within a bound (FLANN tests dist < worstDist()).
class FlannNearest final : public flann::ResultSet<float> {
 public:
  explicit FlannNearest(float limit) : worst_(detail::inclusive_bound<float>(limit)) {}
  bool full() const override { return true; }
  void addPoint(float dist, std::size_t index) override {
    if (dist < worst_) {
      worst_ = dist;
      index_ = index;
    }
  }
  float worstDist() const override { return worst_; }
  std::size_t index() const { return index_; }

 private:
  float worst_;
  std::size_t index_ = std::numeric_limits<std::size_t>::max();
};

// k best within a bound; k may be "all".
class FlannKnn final : public flann::ResultSet<float> {
 public:
  FlannKnn(std::size_t k, float limit, std::vector<std::pair<float, std::size_t>>& out)
      : k_(k), limit_(detail::inclusive_bound<float>(limit)), out_(out) {
    out_.clear();
  }
  bool full() const override { return true; }
  void addPoint(float dist, std::size_t index) override {
    if (dist >= worstDist()) return;
    if (out_.size() == k_) out_.pop_back();
    auto it = std::upper_bound(out_.begin(), out_.end(), dist,
                               [](float v, const std::pair<float, std::size_t>& e) { return v < e.first; });
    out_.insert(it, {dist, index});
  }
  float worstDist() const override { return out_.size() == k_ ? out_.back().first : limit_; }

 private:
  std::size_t k_;
  float limit_;
  std::vector<std::pair<float, std::size_t>>& out_;
};

// Radius without a cap: unsorted collection, sorted afterwards.
class FlannAllWithin final : public flann::ResultSet<float> {
 public:
  FlannAllWithin(float limit, std::vector<std::pair<float, std::size_t>>& out) : limit_(detail::inclusive_bound<float>(limit)), out_(out) {
    out_.clear();
  }
  bool full() const override { return true; }
  void addPoint(float dist, std::size_t index) override {
    if (dist < limit_) out_.emplace_back(dist, index);
  }
  float worstDist() const override { return limit_; }

 private:
  float limit_;
  std::vector<std::pair<float, std::size_t>>& out_;
};
}  // namespace

struct FlannIndex::Impl {
  std::vector<float> flat;
  std::unique_ptr<flann::NNIndex<FlannDist>> index;
  flann::SearchParams search;
};

void FlannParams::validate() const {
  require_in_range("flann.leaf_size", leaf_size, 1, 256);
  require_in_range("flann.trees", trees, 1, 64);
  require_in_range("flann.checks", checks, 1, 1e6);
}

FlannIndex::FlannIndex(Kind kind, FlannParams params) : kind_(kind), params_(params) { params_.validate(); }
FlannIndex::~FlannIndex() = default;

void FlannIndex::build(std::span<const Point3f> points) {
  detail::check_build_input(name().c_str(), points);
  impl_.reset();
  points_.assign(points.begin(), points.end());
  auto impl = std::make_unique<Impl>();
  impl->flat.resize(points.size() * 3);
  for (std::size_t i = 0; i < points.size(); ++i)
    for (int d = 0; d < 3; ++d) impl->flat[3 * i + static_cast<std::size_t>(d)] = points[i][d];
  flann::Matrix<float> data(impl->flat.data(), points.size(), 3);
  if (kind_ == Kind::kSingle) {
    impl->index = std::make_unique<flann::KDTreeSingleIndex<FlannDist>>(
        data, flann::KDTreeSingleIndexParams(params_.leaf_size, true));
    impl->search = flann::SearchParams(flann::FLANN_CHECKS_UNLIMITED);
  } else {
    impl->index = std::make_unique<flann::KDTreeIndex<FlannDist>>(data, flann::KDTreeIndexParams(params_.trees));
    impl->search = flann::SearchParams(params_.checks);
  }
  impl->index->buildIndex();
  impl_ = std::move(impl);
}

Neighbor FlannIndex::nearest(const Point3f& query, float max_dist) const {
  detail::check_query(name().c_str(), impl_ != nullptr, query);
  detail::check_distance(name().c_str(), "max_dist", max_dist);
  const float limit = squared_limit(max_dist);
  FlannNearest rs(limit);
  impl_->index->findNeighbors(rs, query.data(), impl_->search);
  if (rs.index() >= points_.size()) return Neighbor{};
  const auto i = static_cast<std::uint32_t>(rs.index());
  const float d = squared_distance(query, points_[i]);
  if (!(d <= limit)) return Neighbor{};
  return Neighbor{i, d};
}

void FlannIndex::knn(const Point3f& query, std::size_t k, float max_dist, std::vector<Neighbor>& out) const {
  detail::check_query(name().c_str(), impl_ != nullptr, query);
  detail::check_distance(name().c_str(), "max_dist", max_dist);
  out.clear();
  if (k == 0) return;
  const float limit = squared_limit(max_dist);
  std::vector<std::pair<float, std::size_t>> found;
  if (k >= points_.size()) {
    FlannAllWithin rs(limit, found);
    impl_->index->findNeighbors(rs, query.data(), impl_->search);
  } else {
    FlannKnn rs(k, limit, found);
    impl_->index->findNeighbors(rs, query.data(), impl_->search);
  }
  for (const auto& [dn, i] : found) {
    const auto u = static_cast<std::uint32_t>(i);
    const float d = squared_distance(query, points_[u]);
    if (d <= limit) out.push_back(Neighbor{u, d});
  }
  std::sort(out.begin(), out.end(), [](const Neighbor& a, const Neighbor& b) { return a.sq_dist < b.sq_dist; });
}

void FlannIndex::radius(const Point3f& query, float r, std::size_t max_results, std::vector<Neighbor>& out) const {
  detail::check_distance(name().c_str(), "radius", r);
  knn(query, max_results == 0 ? points_.size() : max_results, r, out);
}

void FlannIndex::nearest_batch(std::span<const Point3f> queries, float max_dist, std::span<Neighbor> out,
                               int threads) const {
  detail::check_batch(queries.size(), out.size(), threads);
  auto run = [&](std::size_t b, std::size_t e) {
    for (std::size_t i = b; i < e; ++i) out[i] = nearest(queries[i], max_dist);
  };
  for_each_range(threads, queries.size(), 256, run);
}

}  // namespace rescuemap
