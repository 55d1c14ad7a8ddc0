// Interpolated pose series and the tf tree (tf2's BufferCore, reduced to what
// mapping needs: chain lookups at one stamp).

#include "rescuemap/io/bag/tf_tree.hpp"

#include <algorithm>
#include <Eigen/Geometry>

namespace rescuemap {

Transform interpolate(const Transform& a, const Transform& b, double s) {
  const Eigen::Quaterniond qa(a.rotation()), qb(b.rotation());
  Transform T = Transform::Identity();
  T.linear() = qa.slerp(s, qb).toRotationMatrix();
  T.translation() = (1.0 - s) * a.translation() + s * b.translation();
  return T;
}

void PoseSeries::sort() {
  std::stable_sort(samples_.begin(), samples_.end(),
                   [](const StampedTransform& x, const StampedTransform& y) { return x.stamp_ns < y.stamp_ns; });
}

std::optional<Transform> PoseSeries::at(std::int64_t t, std::int64_t max_extrapolation_ns) const {
  if (samples_.empty()) return std::nullopt;
  if (t <= samples_.front().stamp_ns) {
    if (stamp_distance(samples_.front().stamp_ns, t) > static_cast<std::uint64_t>(max_extrapolation_ns)) return std::nullopt;
    return samples_.front().T;
  }
  if (t >= samples_.back().stamp_ns) {
    if (stamp_distance(t, samples_.back().stamp_ns) > static_cast<std::uint64_t>(max_extrapolation_ns)) return std::nullopt;
    return samples_.back().T;
  }
  const auto hi = std::upper_bound(samples_.begin(), samples_.end(), t,
                                   [](std::int64_t v, const StampedTransform& s) { return v < s.stamp_ns; });
  const auto lo = hi - 1;
  if (lo->stamp_ns == t) return lo->T;
  const double s = static_cast<double>(stamp_distance(t, lo->stamp_ns)) / static_cast<double>(stamp_distance(hi->stamp_ns, lo->stamp_ns));
  return interpolate(lo->T, hi->T, s);
}

void TfTree::add(const std::string& parent, const std::string& child, std::int64_t stamp_ns, const Transform& T,
                 bool is_static) {
  Edge& e = edges_[child];
  if (e.series.empty() || e.parent != parent) {
    // A re-parented frame starts over (tf2 does the same: the latest parent wins).
    e = Edge{parent, is_static, {}};
  }
  if (is_static) e = Edge{parent, true, {}};  // the latest static transform replaces the earlier one
  e.series.add(stamp_ns, T);
}

void TfTree::sort() {
  for (auto& [c, e] : edges_) e.series.sort();
}

bool TfTree::has_frame(const std::string& f) const {
  if (edges_.count(f)) return true;
  for (const auto& [c, e] : edges_)
    if (e.parent == f) return true;
  return false;
}

std::optional<Transform> TfTree::lookup(const std::string& target, const std::string& source, std::int64_t t,
                                        std::int64_t max_extrapolation_ns, std::string* why) const {
  if (target == source) return Transform::Identity();
  // Ancestors of each frame with T_frame_ancestor... as T_ancestor_frame.
  auto chain = [&](const std::string& f, std::vector<std::pair<std::string, Transform>>& out) -> bool {
    out.clear();
    out.emplace_back(f, Transform::Identity());
    std::string cur = f;
    for (std::size_t guard = 0; guard <= edges_.size(); ++guard) {
      auto it = edges_.find(cur);
      if (it == edges_.end()) return true;
      const Edge& e = it->second;
      auto T = e.series.at(t, e.is_static ? INT64_MAX : max_extrapolation_ns);
      if (!T) {
        if (why) *why = "tf " + e.parent + " -> " + cur + " has no transform near stamp " + std::to_string(t) + " ns";
        return false;
      }
      out.emplace_back(e.parent, (*T) * out.back().second);  // T_parent_f = T_parent_cur * T_cur_f
      cur = e.parent;
    }
    if (why) *why = "tf has a cycle through " + f;
    return false;
  };
  std::vector<std::pair<std::string, Transform>> a, b;
  if (!chain(source, a) || !chain(target, b)) return std::nullopt;
  for (const auto& [fa, T_fa_source] : a)
    for (const auto& [fb, T_fb_target] : b)
      if (fa == fb) return T_fb_target.inverse() * T_fa_source;
  if (why) *why = "tf has no path between " + target + " and " + source;
  return std::nullopt;
}

}  // namespace rescuemap
