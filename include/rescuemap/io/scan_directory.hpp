#pragma once
// A directory of numbered scans, as 3DTK's slam6D and show read them.

#include <filesystem>
#include <vector>

namespace rescuemap {

struct ScanEntry {
  int number;
  std::filesystem::path cloud;
  std::filesystem::path pose;  /* empty if none */
  std::filesystem::path frames;  // empty if none
};

// 3DTK-style directory: scanNNN.3d / .asc (+ .pose, .frames), or numbered .ply/.pcd/.bin; ordered by number;
// start/end inclusive like 3DTK's -s/-e (-1 = open). Throws ParseError for a directory with no scans.
// A file is numbered by the digits at the end of its stem (bun045.ply -> 45). When one number has
// clouds in several formats, the first of .3d .asc .ply .pcd .bin .xyz wins.
std::vector<ScanEntry> list_scan_directory(const std::filesystem::path& dir, int start = -1, int end = -1);

}  // namespace rescuemap
