#pragma once
// A directory of numbered scans, as 3DTK's slam6D and show read them.

#include <filesystem>
#include <limits>
#include <vector>

namespace rescuemap {

struct ScanEntry {
  int number;
  std::filesystem::path cloud;
  std::filesystem::path pose;  /* empty if none */
  std::filesystem::path frames;  // empty if none
  double stamp_s = std::numeric_limits<double>::quiet_NaN();  // s, from a time-stamped name; NaN for indices
};

// 3DTK-style directory: scanNNN.3d / .asc (+ .pose, .frames), or numbered .ply/.pcd/.bin; ordered by number;
// start/end inclusive like 3DTK's -s/-e (-1 = open). Throws ParseError for a directory with no scans.
// Order rule (docs/io.md, "Scan directory order"): a stem ending in a time stamp, ISO-like
// "YYYYMMDDThhmmss[.frac]" (also with '-', ':' or '_') or "<sec>.<frac>" (ROS pointcloud_to_pcd),
// is ordered by that time, the fraction read as a decimal fraction (so .060407 < .160407) and
// numbered 0, 1, 2 ... in that order; any other stem is numbered by the digits at its end
// (bun045.ply -> 45). A directory that mixes the two kinds is refused. When one stem has clouds
// in several formats, the first of .3d .asc .ply .pcd .bin .xyz wins; two different stems with the
// same number or stamp are refused, naming both. A .pose/.frames that exists but is not a regular
// file (a directory, FIFO, device) is refused.
std::vector<ScanEntry> list_scan_directory(const std::filesystem::path& dir, int start = -1, int end = -1);

}  // namespace rescuemap
