#pragma once
// How a scan source reads its scans: one load-options struct for every input
// kind and every front end, and the one pose rule (docs/io.md, "Scan sources").

#include <cstddef>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "rescuemap/io/bag/bag_scan_source.hpp"
#include "rescuemap/io/cloud_io.hpp"
#include "rescuemap/io/trajectory_io.hpp"

namespace rescuemap::pipeline {

// What is done to every cloud as it is loaded, whatever the format.
struct ScanLoadOptions {
  double min_range = 0.0;  // m from the scanner, keep r >= min_range; 0 = no bound [0, 1e4]
  double max_range = 0.0;  // m, keep r <= max_range; 0 = no bound [0, 1e4]
  // Exact (0,0,0) points are a scanner's invalid returns (LiDAR drivers, PCL
  // grabbers), never a measurement: dropped and counted.
  bool drop_zero = true;
  // |coordinate| beyond this (m) is not a laser return (1e30 from a broken driver) and
  // would stop the mapper's index mid-run: dropped and counted, the file named.
  double max_abs_coordinate = kDefaultCoordinateBound;
  // Georeferenced clouds (UTM and the like): keep double coordinates exactly by a run
  // origin (the first scan's, whole metres) subtracted from every point and pose.
  bool shift_large_coordinates = true;
  std::vector<std::string> columns;  // .xyz/.txt column names; empty = from the file (ReadOptions)
  BinLayout bin_layout;              // .bin record layout (default KITTI x,y,z,intensity)
  bool print_warnings = true;        // the readers' warnings and drop counts on stderr

  void validate() const;  // InvalidArgument for out-of-range values
};

// Which pose file of a 3DTK directory gives a scan's pose when no trajectory is given:
// .pose is the odometry (what a mapper starts from), .frames the result of a
// registration (its last line; what a map is evaluated or drawn with).
enum class PoseRule { kOdometry, kRegistered };

struct SourceOptions {
  int start = -1, end = -1;        // scan numbers, inclusive like 3DTK -s/-e (-1 = open)
  std::size_t max_scans = 0;       // at most this many scans (0 = all)
  std::filesystem::path poses;     // TUM / KITTI / bun.conf trajectory; empty = the directory's pose files
  std::optional<Trajectory> trajectory;  // the same, already read (wins over `poses`; named `poses` in errors)
  bool ignore_poses = false;       // every initial pose identity
  PoseRule pose_rule = PoseRule::kOdometry;
  bool require_poses = false;      // a directory scan with no pose file (and no trajectory) is an error, not identity
  ScanLoadOptions load;
  BagScanSourceParams bag;         // topics and frames of a ROS bag input
};

}  // namespace rescuemap::pipeline
