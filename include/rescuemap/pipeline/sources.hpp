#pragma once
// The scan sources (pipeline/scan_source.hpp) and the one entry point that picks
// one from a path. The pose rule for a directory of clouds (docs/io.md):
//   1. --poses FILE given: a bun.conf names the scans (its order is the sequence);
//      a TUM/KITTI trajectory gives scan N the pose stamped N if every scan has one,
//      else a time-stamped file name the pose stamped with its time (1 ms), else the
//      i-th pose to the i-th scan if the counts agree; else it is an error;
//   2. else, per scan, by SourceOptions::pose_rule: kOdometry takes scanNNN.pose, then
//      the last line of scanNNN.frames; kRegistered the other way round;
//   3. else identity. ignore_poses makes every pose identity.

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "rescuemap/io/dump.hpp"
#include "rescuemap/pipeline/scan_source.hpp"
#include "rescuemap/pipeline/source_options.hpp"
#include "rescuemap/sim/simulation_params.hpp"

namespace rescuemap::pipeline {

// Any recorded input, by what the path is: a dump (directory with dump.rmd or the
// file), a raw 2D log (.rmlog), a ROS bag (.bag .db3 .mcap, rosbag2 directory), or a
// directory of scans (3DTK scanNNN.3d/.asc, numbered or time-stamped .ply/.pcd/.bin/.xyz)
// with the pose rule above. Throws ParseError for an unreadable or empty input.
std::unique_ptr<ScanSource> open_scan_source(const std::filesystem::path& input, const SourceOptions& options = {});

// The simulated robot in the arena of `params` (sim/robot_run.hpp); raw = from its 2D scans and
// actuator readings through 3D assembly. max_scans 0 = all stops.
std::unique_ptr<ScanSource> make_simulated_source(const SimulationParams& params, std::uint64_t seed,
                                                  std::size_t max_scans = 0, bool raw = false);
// The scans of a dump already in memory (resume). paced_by_stamps: their stamps are a
// recording's clock (ScanSource::paced_by_stamps; tests of stamp pacing).
std::unique_ptr<ScanSource> make_memory_source(std::vector<DumpScan> scans, std::string name,
                                               bool paced_by_stamps = false);
// `first` then `second` from second_start on: a resumed run (recovered dump, then the live source).
std::unique_ptr<ScanSource> make_chained_source(std::unique_ptr<ScanSource> first,
                                                std::unique_ptr<ScanSource> second, std::size_t second_start);

// One scan of a directory as the pose rule above plans it, before anything is read.
struct DirectoryScan {
  std::filesystem::path cloud;
  int number = 0;
  std::string name;                               // "scan045", a bun.conf stem
  Transform T_odom_scan = Transform::Identity();  // in the file's frame (before any origin shift)
  double stamp = 0.0;
  std::filesystem::path pose_file;                // where the pose came from (empty: identity)
};
// The scans of a directory (3DTK, numbered or time-stamped clouds, bun.conf) in
// sequence order with their poses by the rule above: what open_scan_source reads,
// for front ends that inspect the files themselves (rescuemap info). Throws
// ParseError as open_scan_source does.
std::vector<DirectoryScan> list_directory_scans(const std::filesystem::path& dir, const SourceOptions& options = {});

// Every remaining scan of a source, in order (benchmarks and tests that need the whole run in memory).
std::vector<SourceScan> read_all(ScanSource& source);

// 3DTK-style scan name of a scan number: scan000, scan045, scan1234.
std::string scan_name(int number);

}  // namespace rescuemap::pipeline
