#include "rescuemap/search/backends/ann_index.hpp"

#include <ANN/ANN.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <mutex>

#include "rescuemap/core/error.hpp"
#include "rescuemap/search/detail/checks.hpp"
#include "rescuemap/search/distance.hpp"

namespace rescuemap {

namespace {
// ANN's search globals are shared by all trees in the process: one lock for all.
std::mutex& ann_mutex() {
  static std::mutex m;  // guards third-party global state only; holds no settings
  return m;
}
}  // namespace

struct AnnIndex::Impl {
  ANNpointArray pts = nullptr;
  std::unique_ptr<ANNkd_tree> tree;
  ~Impl() {
    tree.reset();
    if (pts != nullptr) annDeallocPts(pts);
  }
};

void AnnParams::validate() const { require_in_range("ann.bucket_size", bucket_size, 1, 256); }

AnnIndex::AnnIndex(Kind kind, AnnParams params) : kind_(kind), params_(params) { params_.validate(); }
AnnIndex::~AnnIndex() {
  std::lock_guard<std::mutex> lock(ann_mutex());
  impl_.reset();
}

void AnnIndex::build(std::span<const Point3f> points) {
  detail::check_build_input(name().c_str(), points);
  std::lock_guard<std::mutex> lock(ann_mutex());
  impl_.reset();
  points_.assign(points.begin(), points.end());
  auto impl = std::make_unique<Impl>();
  const int n = static_cast<int>(points.size());
  impl->pts = annAllocPts(n, 3);
  for (int i = 0; i < n; ++i)
    for (int d = 0; d < 3; ++d) impl->pts[i][d] = static_cast<double>(points[static_cast<std::size_t>(i)][d]);
  if (kind_ == Kind::kKdTree)
    impl->tree = std::make_unique<ANNkd_tree>(impl->pts, n, 3, params_.bucket_size);
  else
    // ANN_BD_SUGGEST and ANN_BD_SIMPLE recurse without end (stack overflow) on
    // 3dtk_dat scan000 (77,595 points, 156 duplicates); the centroid shrinking
    // rule builds it, so the bd-tree uses that.
    impl->tree = std::make_unique<ANNbd_tree>(impl->pts, n, 3, params_.bucket_size, ANN_KD_SUGGEST, ANN_BD_CENTROID);
  impl_ = std::move(impl);
}

Neighbor AnnIndex::nearest(const Point3f& query, float max_dist) const {
  detail::check_query(name().c_str(), impl_ != nullptr, query);
  detail::check_distance(name().c_str(), "max_dist", max_dist);
  const float limit = squared_limit(max_dist);
  double q[3] = {query.x(), query.y(), query.z()};
  ANNidx idx = ANN_NULL_IDX;
  ANNdist dd = 0;
  {
    std::lock_guard<std::mutex> lock(ann_mutex());
    impl_->tree->annkFRSearch(q, detail::inclusive_bound<double>(limit), 1, &idx, &dd, 0.0);
  }
  if (idx == ANN_NULL_IDX || idx < 0) return Neighbor{};
  const auto i = static_cast<std::uint32_t>(idx);
  const float d = squared_distance(query, points_[i]);
  if (!(d <= limit)) return Neighbor{};
  return Neighbor{i, d};
}

void AnnIndex::knn(const Point3f& query, std::size_t k, float max_dist, std::vector<Neighbor>& out) const {
  detail::check_query(name().c_str(), impl_ != nullptr, query);
  detail::check_distance(name().c_str(), "max_dist", max_dist);
  out.clear();
  if (k == 0) return;
  const float limit = squared_limit(max_dist);
  double q[3] = {query.x(), query.y(), query.z()};
  std::vector<ANNidx> idx;
  std::vector<ANNdist> dd;
  {
    std::lock_guard<std::mutex> lock(ann_mutex());
    int want = static_cast<int>(std::min(k, points_.size()));
    if (k >= points_.size()) want = impl_->tree->annkFRSearch(q, detail::inclusive_bound<double>(limit), 0, nullptr, nullptr, 0.0);
    if (want == 0) return;
    idx.assign(static_cast<std::size_t>(want), ANN_NULL_IDX);
    dd.assign(static_cast<std::size_t>(want), 0.0);
    impl_->tree->annkFRSearch(q, detail::inclusive_bound<double>(limit), want, idx.data(), dd.data(), 0.0);
  }
  for (const ANNidx i : idx) {
    if (i == ANN_NULL_IDX || i < 0) continue;
    const auto u = static_cast<std::uint32_t>(i);
    const float d = squared_distance(query, points_[u]);
    if (d <= limit) out.push_back(Neighbor{u, d});
  }
  std::sort(out.begin(), out.end(), [](const Neighbor& a, const Neighbor& b) { return a.sq_dist < b.sq_dist; });
}

void AnnIndex::radius(const Point3f& query, float r, std::size_t max_results, std::vector<Neighbor>& out) const {
  detail::check_distance(name().c_str(), "radius", r);
  knn(query, max_results == 0 ? points_.size() : max_results, r, out);
}

void AnnIndex::nearest_batch(std::span<const Point3f> queries, float max_dist, std::span<Neighbor> out,
                             int threads) const {
  detail::check_batch(queries.size(), out.size(), threads);
  for (std::size_t i = 0; i < queries.size(); ++i) out[i] = nearest(queries[i], max_dist);
}

}  // namespace rescuemap
