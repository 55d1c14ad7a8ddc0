#include "rescuemap/eval/revisits.hpp"

#include <algorithm>
#include <cmath>
#include <string>

#include "rescuemap/core/error.hpp"
#include "rescuemap/core/parallel.hpp"
#include "detail/median.hpp"
#include "rescuemap/search/kdtree.hpp"

namespace rescuemap {

namespace {

std::vector<Point3f> in_range(const PointCloud& cloud, double lo, double hi, int step) {
  std::vector<Point3f> out;
  const double lo2 = lo * lo, hi2 = hi * hi;
  std::size_t k = 0;
  for (const Point3f& p : cloud.points) {
    if (!p.allFinite()) continue;
    const double r2 = p.cast<double>().squaredNorm();
    if (r2 < lo2 || r2 > hi2) continue;
    if (k++ % static_cast<std::size_t>(step) == 0) out.push_back(p);
  }
  return out;
}


}  // namespace

void RevisitParams::validate() const {
  require_in_range("revisits.min_range", min_range, 0.0, 1e4);
  require_in_range("revisits.max_range", max_range, 0.0, 1e4);
  if (!(max_range > min_range)) throw InvalidArgument("revisits.max_range must be larger than min_range");
  require_in_range("revisits.sample_step", sample_step, 1, 1e6);
  require_in_range("revisits.max_dist", max_dist, 1e-9, 1e4);
  require_in_range("revisits.good_dist", good_dist, 1e-9, max_dist);
  require_in_range("revisits.broken_median", broken_median, 1e-9, 1e4);
  require_in_range("revisits.broken_share", broken_share, 0.0, 1.0);
  require_in_range("revisits.threads", threads, 1, 1024);
}

ConsistencyResult pair_consistency(std::span<const PointCloud> clouds, std::span<const Transform> poses,
                                   std::span<const std::pair<int, int>> pairs, const RevisitParams& params) {
  params.validate();
  if (clouds.size() != poses.size())
    throw InvalidArgument("pair_consistency: " + std::to_string(poses.size()) + " poses for " +
                          std::to_string(clouds.size()) + " scans");
  for (const auto& [i, j] : pairs)
    if (i < 0 || j < 0 || static_cast<std::size_t>(i) >= clouds.size() ||
        static_cast<std::size_t>(j) >= clouds.size() || i == j)
      throw InvalidArgument("pair_consistency: pair (" + std::to_string(i) + ", " + std::to_string(j) +
                            ") is not two different scans of [0, " + std::to_string(clouds.size()) + ")");
  ConsistencyResult result;
  result.pairs.resize(pairs.size());
  // One pair per block: each builds its own tree over scan i (a few thousand to
  // 100k points), so blocks are independent and the result is thread-count free.
  for_each_block(params.threads, pairs.size(), [&](std::size_t k) {
    const auto [i, j] = pairs[k];
    PairConsistency& pc = result.pairs[k];
    pc.i = i;
    pc.j = j;
    std::vector<Point3f> target =
        in_range(clouds[static_cast<std::size_t>(i)], params.min_range, params.max_range, 1);
    std::vector<Point3f> query =
        in_range(clouds[static_cast<std::size_t>(j)], params.min_range, params.max_range, params.sample_step);
    pc.queries = query.size();
    if (target.empty() || query.empty()) return;
    // Both into scan i's frame (relative pose in double): no precision lost to map coordinates.
    const Transform T_i_j = poses[static_cast<std::size_t>(i)].inverse() * poses[static_cast<std::size_t>(j)];
    transform_in_place(T_i_j, query);
    KdTree tree;
    tree.build(target);
    std::vector<double> d;
    d.reserve(query.size());
    std::size_t good = 0;
    for (const Point3f& q : query) {
      const Neighbor n = tree.nearest(q, static_cast<float>(params.max_dist));
      if (!n.found()) continue;
      const double dist = std::sqrt(static_cast<double>(n.sq_dist));
      d.push_back(dist);
      if (dist <= params.good_dist) ++good;
    }
    pc.matched = d.size();
    pc.median = detail::median_of(std::move(d));
    pc.share = static_cast<double>(good) / static_cast<double>(pc.queries);
  });
  double sum_median = 0.0, sum_share = 0.0;
  int with_median = 0;
  for (PairConsistency& pc : result.pairs) {
    pc.broken = !(pc.median <= params.broken_median) || pc.share < params.broken_share;
    if (pc.broken) ++result.broken;
    if (std::isfinite(pc.median)) {
      sum_median += pc.median;
      ++with_median;
    }
    sum_share += pc.share;
  }
  if (with_median > 0) result.mean_median = sum_median / with_median;
  if (!result.pairs.empty()) result.mean_share = sum_share / static_cast<double>(result.pairs.size());
  return result;
}

std::vector<std::pair<int, int>> consecutive_pairs(std::size_t scans) {
  std::vector<std::pair<int, int>> out;
  for (std::size_t j = 1; j < scans; ++j) out.emplace_back(static_cast<int>(j - 1), static_cast<int>(j));
  return out;
}

std::vector<std::pair<int, int>> revisit_pairs_from_trajectory(std::span<const Transform> poses, int min_gap,
                                                               double radius) {
  require_in_range("revisits.min_gap", min_gap, 1, 1e9);
  require_in_range("revisits.radius", radius, 0.0, 1e6);
  std::vector<std::pair<int, int>> out;
  const int n = static_cast<int>(poses.size());
  for (int j = 0; j < n; ++j) {
    int best = -1;
    double best_d = radius;
    for (int i = 0; i + min_gap <= j; ++i) {
      const double d = (poses[static_cast<std::size_t>(i)].translation() -
                        poses[static_cast<std::size_t>(j)].translation()).norm();
      if (d <= best_d) {
        best_d = d;
        best = i;
      }
    }
    if (best >= 0) out.emplace_back(best, j);
  }
  return out;
}

std::vector<SegmentDrift> segment_drift(std::span<const Transform> estimate, std::span<const Transform> reference,
                                        int segment) {
  require_in_range("revisits.segment", segment, 1, 1e9);
  if (estimate.size() != reference.size())
    throw InvalidArgument("segment_drift: " + std::to_string(estimate.size()) + " estimated poses for " +
                          std::to_string(reference.size()) + " reference poses");
  std::vector<SegmentDrift> out;
  const int n = static_cast<int>(estimate.size());
  for (int a = 0; a + segment < n; a += segment) {
    const int b = a + segment;
    SegmentDrift s;
    s.from = a;
    s.to = b;
    for (int k = a; k < b; ++k)
      s.path_m += (reference[static_cast<std::size_t>(k + 1)].translation() -
                   reference[static_cast<std::size_t>(k)].translation()).norm();
    const Transform E = (reference[static_cast<std::size_t>(a)].inverse() * reference[static_cast<std::size_t>(b)])
                            .inverse() *
                        (estimate[static_cast<std::size_t>(a)].inverse() * estimate[static_cast<std::size_t>(b)]);
    s.translation_m = E.translation().norm();
    s.rotation_deg = rotation_angle(E) * 180.0 / M_PI;
    s.percent = s.path_m > 0.0 ? 100.0 * s.translation_m / s.path_m : 0.0;
    out.push_back(s);
  }
  return out;
}

}  // namespace rescuemap
