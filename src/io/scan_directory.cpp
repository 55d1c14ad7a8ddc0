// Numbered scan directories, as 3DTK's scan_io readers enumerate them
// (scan%03d.3d with scan%03d.pose beside it, -s/-e inclusive).

#include "rescuemap/io/scan_directory.hpp"

#include <algorithm>
#include <map>
#include <string>

#include "detail/text.hpp"
#include "rescuemap/core/error.hpp"

namespace rescuemap {

std::vector<ScanEntry> list_scan_directory(const std::filesystem::path& dir, int start, int end) {
  std::error_code ec;
  if (!std::filesystem::is_directory(dir, ec))
    throw ParseError(dir.string(), ParseError::Where::kNone, 0, "not a directory");
  static constexpr const char* kPriority[] = {".3d", ".asc", ".ply", ".pcd", ".bin", ".xyz"};
  auto rank = [](const std::string& ext) {
    for (int i = 0; i < 6; ++i)
      if (ext == kPriority[i]) return i;
    return -1;
  };
  struct Best {
    int rank;
    std::filesystem::path path;
  };
  std::map<int, Best> best;
  for (const auto& entry : std::filesystem::directory_iterator(dir, ec)) {
    if (!entry.is_regular_file(ec)) continue;
    const std::filesystem::path& p = entry.path();
    const int r = rank(io_detail::lower(p.extension().string()));
    if (r < 0) continue;
    const std::string stem = p.stem().string();
    std::size_t d = stem.size();
    while (d > 0 && stem[d - 1] >= '0' && stem[d - 1] <= '9') --d;
    if (d == stem.size() || stem.size() - d > 9) continue;  // not numbered
    const int number = std::stoi(stem.substr(d));
    if ((start >= 0 && number < start) || (end >= 0 && number > end)) continue;
    auto it = best.find(number);
    if (it == best.end() || r < it->second.rank || (r == it->second.rank && p < it->second.path))
      best[number] = Best{r, p};
  }
  if (ec) throw ParseError(dir.string(), ParseError::Where::kNone, 0, "cannot list directory: " + ec.message());
  if (best.empty()) {
    std::string range;
    if (start >= 0 || end >= 0) range = " in range " + std::to_string(start) + ".." + std::to_string(end);
    throw ParseError(dir.string(), ParseError::Where::kNone, 0,
                     "no numbered scans" + range + " (expected scanNNN.3d/.asc or numbered .ply/.pcd/.bin/.xyz)");
  }
  std::vector<ScanEntry> out;
  for (const auto& [number, b] : best) {
    ScanEntry e{number, b.path, {}, {}};
    std::filesystem::path pose = b.path, frames = b.path;
    pose.replace_extension(".pose");
    frames.replace_extension(".frames");
    if (std::filesystem::is_regular_file(pose, ec)) e.pose = pose;
    if (std::filesystem::is_regular_file(frames, ec)) e.frames = frames;
    out.push_back(std::move(e));
  }
  return out;
}

}  // namespace rescuemap
