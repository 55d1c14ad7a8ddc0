#pragma once
// Where 3D scans come from, for every front end (map, serve, eval, terrain, the
// benchmarks and the data tests): one interface, one set of sources, one rule for
// poses and load options (docs/io.md, "Scan sources"). A source is read lazily
// (one scan in memory at a time before the mapper) and is indexable, so a
// resumed run skips what it has mapped already.

#include <cstddef>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "rescuemap/mapping/mapper.hpp"

namespace rescuemap {
struct BagScanSet;
}

namespace rescuemap::pipeline {

struct SourceScan {
  std::size_t source_index = 0;  // position in the source (survives a resume)
  int number = 0;                // the scan's number (file name, dump or log index; bun.conf: its line)
  std::string name;              // "scan045", a bun.conf stem: names .frames files and report rows
  ScanInput input;               // cloud in the scan frame (shifted by origin(), see below), odometry pose
  bool replay = false;           // recovered from a dump on resume: mapped at once, never paced
};

class ScanSource {
 public:
  virtual ~ScanSource() = default;
  // The next scan, or nullopt at the end. May take a while (simulation, file reading).
  virtual std::optional<SourceScan> next() = 0;
  // The next next() returns the scan at `index` (resume after a dump).
  virtual void skip_to(std::size_t index) = 0;
  virtual std::size_t size() const = 0;  // number of scans in the source
  virtual std::string describe() const = 0;
  // "3dtk", "clouds+trajectory", "bun.conf", "dump", "raw-log", "bag-pointcloud2", "simulation", ...
  virtual std::string kind() const = 0;
  // Whether the source is a live robot (paced like one by default).
  virtual bool live() const { return false; }
  // Whether the scans' stamps are the clock of a recording (a ROS bag: header
  // stamps in s since the epoch), so that a session can replay them at the
  // recording's own pace (SessionParams::stamp_speedup) instead of a fixed period.
  virtual bool paced_by_stamps() const { return false; }
  // Georeferenced input (docs/io.md, "Double precision"): the run's origin in the
  // file's frame (m, double; whole metres), subtracted from every point and
  // conjugated into every pose, so the mapper works near zero in float. The
  // front ends add it back when they write (pipeline/origin_shift.hpp). Zero
  // when the input needs no shift.
  virtual Eigen::Vector3d origin() const { return Eigen::Vector3d::Zero(); }
  // The bag the scans came from (topics, frames, pose source) for reports; null for other sources.
  virtual const BagScanSet* bag() const { return nullptr; }
};

}  // namespace rescuemap::pipeline
