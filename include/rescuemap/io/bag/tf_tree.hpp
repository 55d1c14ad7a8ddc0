#pragma once
// Poses over time from a bag: a series of timestamped transforms interpolated
// to a query stamp (odometry, one tf edge), and the tf tree of /tf and
// /tf_static chained between two frames (REP 105: map -> odom -> base_link -> sensor).

#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "rescuemap/core/transform.hpp"

namespace rescuemap {

struct StampedTransform {
  std::int64_t stamp_ns = 0;
  Transform T = Transform::Identity();
};

// Samples sorted by stamp; at() interpolates linearly in translation and by slerp
// in rotation, and extrapolates no further than max_extrapolation_ns (nullopt beyond).
class PoseSeries {
 public:
  void add(std::int64_t stamp_ns, const Transform& T) { samples_.push_back({stamp_ns, T}); }
  void sort();  // stable by stamp (tf messages may arrive out of order)
  bool empty() const { return samples_.empty(); }
  std::size_t size() const { return samples_.size(); }
  const std::vector<StampedTransform>& samples() const { return samples_; }
  std::optional<Transform> at(std::int64_t stamp_ns, std::int64_t max_extrapolation_ns) const;

 private:
  std::vector<StampedTransform> samples_;
};

Transform interpolate(const Transform& a, const Transform& b, double s);  // s in [0, 1]

// a - b in ns without signed overflow (stamps from a hostile file may lie 2^63 apart:
// the difference then wraps instead of being undefined).
inline std::int64_t stamp_diff(std::int64_t a, std::int64_t b) {
  return static_cast<std::int64_t>(static_cast<std::uint64_t>(a) - static_cast<std::uint64_t>(b));
}
// |a - b| in ns, exact for any two stamps.
inline std::uint64_t stamp_distance(std::int64_t a, std::int64_t b) {
  return a > b ? static_cast<std::uint64_t>(a) - static_cast<std::uint64_t>(b)
               : static_cast<std::uint64_t>(b) - static_cast<std::uint64_t>(a);
}

// tf: each child frame has one parent; static edges hold for all times.
class TfTree {
 public:
  void add(const std::string& parent, const std::string& child, std::int64_t stamp_ns, const Transform& T_parent_child,
           bool is_static);
  void sort();
  bool has_frame(const std::string& f) const;
  // T_target_source at the stamp, or nullopt with `why` naming the missing link
  // (no path between the frames, or a dynamic edge without data near the stamp).
  std::optional<Transform> lookup(const std::string& target, const std::string& source, std::int64_t stamp_ns,
                                  std::int64_t max_extrapolation_ns, std::string* why) const;

 private:
  struct Edge {
    std::string parent;
    bool is_static = false;
    PoseSeries series;
  };
  std::map<std::string, Edge> edges_;  // by child frame
};

}  // namespace rescuemap
