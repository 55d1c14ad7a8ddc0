// A ROS bag as a scan source (io/bag/bag_scan_source.hpp): its scans decoded up
// front (one pass for poses and tf, one for the scans), with the bag's stamps.

#include <cmath>
#include <memory>
#include <utility>

#include "detail/cloud_loader.hpp"
#include "rescuemap/io/bag/bag_reader.hpp"
#include "rescuemap/io/bag/bag_scan_source.hpp"
#include "rescuemap/pipeline/sources.hpp"

namespace rescuemap::pipeline {

namespace {

class BagSource final : public ScanSource {
 public:
  BagSource(const std::filesystem::path& path, const SourceOptions& o) : read_(detail::read_options(o.load)) {
    auto bag = open_bag(path);
    set_ = read_bag_scans(*bag, o.bag);
    for (std::size_t k = 0; k < set_.scans.size(); ++k)
      if (!((o.start >= 0 && static_cast<int>(k) < o.start) || (o.end >= 0 && static_cast<int>(k) > o.end)))
        keep_.push_back(k);
    if (o.max_scans > 0 && keep_.size() > o.max_scans) keep_.resize(o.max_scans);
  }
  std::optional<SourceScan> next() override {
    if (next_ >= keep_.size()) return std::nullopt;
    BagScan& b = set_.scans[keep_[next_]];
    SourceScan s;
    s.source_index = next_;
    s.number = static_cast<int>(keep_[next_]);
    s.name = scan_name(s.number);
    s.input = ScanInput{std::move(b.cloud), b.T_odom_scan, b.stamp};
    // The load options a file reader applies, by the readers' own filter (io/cloud_io.hpp).
    ReadStats st;
    apply_read_filters(s.input.cloud, read_, st);
    ++next_;
    return s;
  }
  void skip_to(std::size_t index) override { next_ = index; }
  std::size_t size() const override { return keep_.size(); }
  std::string describe() const override {
    return "bag " + set_.file + " (" + set_.kind + " " + set_.scan_topic + ", poses: " + set_.pose_source + ", " +
           std::to_string(keep_.size()) + " scans)";
  }
  std::string kind() const override { return "bag-" + set_.kind; }
  bool paced_by_stamps() const override { return true; }  // header stamps, the robot's clock
  const BagScanSet* bag() const override { return &set_; }

 private:
  ReadOptions read_;
  BagScanSet set_;
  std::vector<std::size_t> keep_;
  std::size_t next_ = 0;
};

}  // namespace

namespace detail {
std::unique_ptr<ScanSource> open_bag_source(const std::filesystem::path& path, const SourceOptions& o) {
  return std::make_unique<BagSource>(path, o);
}
}  // namespace detail

}  // namespace rescuemap::pipeline
