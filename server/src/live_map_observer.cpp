#include "rescuemap/server/live_map_observer.hpp"

namespace rescuemap::server {

PublishedScan published(const ScanReport& r) {
  PublishedScan p;
  p.index = static_cast<std::size_t>(r.index);
  p.accepted = r.accepted;
  p.reason = r.reason;
  p.iterations = r.iterations;
  p.rmse = r.rmse;
  p.inlier_ratio = r.inlier_ratio;
  p.time_ms = r.time_ms;
  return p;
}

void LiveMapObserver::on_start(const std::string& strategy, std::size_t) { live_.set_strategy(strategy); }

void LiveMapObserver::on_scan(const ScanReport& report, const PointCloud& cloud, const Transform& T_map_scan) {
  live_.add_scan(published(report), cloud, T_map_scan);
}

void LiveMapObserver::on_poses(std::uint64_t pose_version,
                               const std::vector<std::pair<std::size_t, Transform>>& changed) {
  live_.update_poses(pose_version, changed);
}

void LiveMapObserver::on_finish() { live_.finish(); }

}  // namespace rescuemap::server
