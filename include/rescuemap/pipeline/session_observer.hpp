#pragma once
// What watches a mapping session (pipeline/mapping_session.hpp) from the mapper's
// thread: the live map of `serve` (server/live_map.hpp), the progress line of
// `map`. Called synchronously after each scan, so an observer must be quick and
// copy nothing large it does not need (the live map copies the scan once).

#include <cstddef>
#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include "rescuemap/mapping/mapper.hpp"

namespace rescuemap::pipeline {

class SessionObserver {
 public:
  virtual ~SessionObserver() = default;
  virtual void on_start(const std::string& /*strategy*/, std::size_t /*scans_in_source*/) {}
  // A scan was mapped: its report, its cloud (scan frame) and its pose T_map_scan.
  virtual void on_scan(const ScanReport& /*report*/, const PointCloud& /*cloud*/, const Transform& /*T_map_scan*/) {}
  // Poses that changed since the last call (loop closure, relaxation), with the mapper's pose_version.
  virtual void on_poses(std::uint64_t /*pose_version*/,
                        const std::vector<std::pair<std::size_t, Transform>>& /*changed*/) {}
  // Mapping ended (source exhausted, stopped, or failed); finish() has run.
  virtual void on_finish() {}
};

}  // namespace rescuemap::pipeline
