#pragma once
// The live map as an observer of a mapping session (pipeline/session_observer.hpp):
// `serve` publishes every mapped scan and every pose correction to its viewers.

#include "rescuemap/pipeline/session_observer.hpp"
#include "rescuemap/server/live_map.hpp"

namespace rescuemap::server {

class LiveMapObserver final : public pipeline::SessionObserver {
 public:
  explicit LiveMapObserver(LiveMap& live) : live_(live) {}
  void on_start(const std::string& strategy, std::size_t scans_in_source) override;
  void on_scan(const ScanReport& report, const PointCloud& cloud, const Transform& T_map_scan) override;
  void on_poses(std::uint64_t pose_version, const std::vector<std::pair<std::size_t, Transform>>& changed) override;
  void on_finish() override;

 private:
  LiveMap& live_;
};

// The per-scan figures the server publishes, from the mapper's report.
PublishedScan published(const ScanReport& report);

}  // namespace rescuemap::server
