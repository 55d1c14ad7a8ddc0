#pragma once
// A deterministic stand-in for rescuemap::Mapper: pose = odometry, rejects
// scans with fewer than 3 points, and every third scan "closes a loop" by moving
// every earlier scan 1 cm (so pose_version bumps). Lets the pipeline tests check
// stages, sinks and publishing without the cost of ICP.

#include <atomic>
#include <vector>

#include "rescuemap/pipeline/map_builder.hpp"

namespace rescuemap::testing {

class FakeMapper final : public pipeline::MapBuilder {
 public:
  const ScanReport& add_scan(ScanInput scan) override {
    ScanReport r;
    r.index = static_cast<int>(poses_.size());
    r.points = scan.cloud.size();
    r.accepted = scan.cloud.size() >= 3;
    r.reason = r.accepted ? "" : "too few points";
    r.time_ms = 1.0;
    r.T_map_scan = scan.T_odom_scan;
    if (r.index > 0 && r.index % 3 == 0) {
      for (Transform& T : poses_) T.translation().x() += 0.01;
      ++version_;
    }
    poses_.push_back(scan.T_odom_scan);
    stamps_.push_back(scan.stamp);
    clouds_.push_back(std::move(scan.cloud));
    reports_.push_back(r);
    return reports_.back();
  }
  void finish() override { finished_ = true; }
  std::size_t num_scans() const override { return poses_.size(); }
  Transform pose(int i) const override { return poses_.at(static_cast<std::size_t>(i)); }
  const PointCloud& scan_cloud(int i) const override { return clouds_.at(static_cast<std::size_t>(i)); }
  std::span<const Point3f> map_points() const override {
    map_.clear();
    for (std::size_t i = 0; i < clouds_.size(); ++i)
      for (const Point3f& p : clouds_[i].points) map_.push_back((poses_[i].cast<float>() * p).eval());
    return map_;
  }
  std::uint64_t pose_version() const override { return version_; }
  double stamp(int i) const override { return stamps_.at(static_cast<std::size_t>(i)); }
  std::string strategy() const override { return "fake"; }
  void settle() override { ++settles_; }
  bool finished() const { return finished_; }
  int settles() const { return settles_; }

 private:
  std::vector<Transform> poses_;
  std::vector<double> stamps_;
  std::vector<PointCloud> clouds_;
  std::vector<ScanReport> reports_;
  mutable std::vector<Point3f> map_;
  std::uint64_t version_ = 0;
  bool finished_ = false;
  std::atomic<int> settles_{0};  // read by the test thread while the session runs
};

}  // namespace rescuemap::testing
