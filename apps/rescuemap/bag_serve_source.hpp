#pragma once
// `serve --input BAG`: the server pipeline's ScanSource over a bag's scans
// (bag_input.hpp's flags choose the topics). Header-only because it is compiled
// only where the server is (serve_command.cpp's RESCUEMAP_HAVE_SERVER block).

#include <cstddef>
#include <memory>
#include <optional>
#include <string>

#include "bag_input.hpp"
#include "rescuemap/io/bag/bag_reader.hpp"
#include "rescuemap/server/scan_source.hpp"

namespace rescuemap::app {

class BagServeSource final : public server::ScanSource {
 public:
  BagServeSource(const std::string& path, const BagCli& cli, std::size_t max_scans) {
    auto bag = open_bag(path);
    set_ = read_bag_scans(*bag, cli.params());
    if (max_scans > 0 && set_.scans.size() > max_scans) set_.scans.resize(max_scans);
  }
  std::optional<server::SourceScan> next() override {
    if (next_ >= set_.scans.size()) return std::nullopt;
    BagScan& s = set_.scans[next_];
    server::SourceScan out;
    out.source_index = next_++;
    out.input = ScanInput{std::move(s.cloud), s.T_odom_scan, s.stamp};
    return out;
  }
  void skip_to(std::size_t index) override { next_ = index; }
  std::size_t size() const override { return set_.scans.size(); }
  std::string describe() const override {
    return "bag " + set_.file + " (" + set_.kind + " " + set_.scan_topic + ", poses: " + set_.pose_source + ", " +
           std::to_string(set_.scans.size()) + " scans)";
  }

 private:
  BagScanSet set_;
  std::size_t next_ = 0;
};

}  // namespace rescuemap::app
