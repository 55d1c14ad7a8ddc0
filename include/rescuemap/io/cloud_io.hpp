#pragma once
// Point cloud files: read and write 3DTK/uos (.3d .asc), PLY, PCD, XYZ text and
// KITTI Velodyne .bin. The reader converts to our frame (metres, right-handed,
// z up) at this edge only; everything inside the library is in our frame.
//
// Errors: malformed input throws rescuemap::ParseError naming the file and the
// 1-based line (text) or the 0-based byte offset (binary); a file that cannot be
// opened throws ParseError with no position. Writers serialise into memory, write
// a temporary file beside the target and rename it over the target, so a failed
// write never leaves a half-written file.

#include <cstddef>
#include <filesystem>
#include <span>
#include <string>

#include "rescuemap/core/point_cloud.hpp"

namespace rescuemap {

enum class CloudFormat { kUos, kPly, kPcd, kXyz, kKittiBin };

// By extension (case-insensitive): .3d .asc -> kUos, .ply, .pcd, .xyz/.txt -> kXyz,
// .bin -> kKittiBin. Throws InvalidArgument for anything else.
CloudFormat cloud_format_from_path(const std::filesystem::path&);
const char* to_string(CloudFormat);  // "uos", "ply", "pcd", "xyz", "kitti_bin"

struct ReadOptions {
  // 3DTK files (.3d/.asc) are left-handed centimetres: converted to our metres/right-handed frame unless false.
  bool convert_3dtk_frame = true;
  bool drop_zero = false;          // drop exact (0,0,0) points
  bool drop_non_finite = false;    // drop NaN/Inf points
  double min_range = 0.0;          // m (after conversion), keep r >= min_range; 0 = no lower bound
  double max_range = 0.0;          // m, keep r <= max_range; 0 = no upper bound

  // Throws InvalidArgument unless 0 <= min_range, 0 <= max_range and (max_range == 0 or min_range <= max_range).
  void validate() const;
};

// What the reader saw. Each dropped point is counted once, under the first rule
// it fails, in the order non-finite, zero, range.
struct ReadStats {
  std::size_t read = 0;  // points in the file
  std::size_t dropped_zero = 0, dropped_non_finite = 0, dropped_range = 0;
  std::size_t dropped() const { return dropped_zero + dropped_non_finite + dropped_range; }
  CloudFormat format = CloudFormat::kUos;
};

PointCloud read_cloud(const std::filesystem::path&, const ReadOptions& = {}, ReadStats* stats = nullptr);

// The same parser on bytes already in memory (used by the fuzzers and by tests);
// `name` is used in error messages only.
PointCloud parse_cloud(std::span<const char> bytes, CloudFormat format, const std::string& name,
                       const ReadOptions& = {}, ReadStats* stats = nullptr);

// The ReadOptions filters (drop_zero, drop_non_finite, min/max_range) on a cloud already in
// memory, adding to `stats`; read_cloud() calls this after the 3DTK frame conversion. Use it
// when a frame conversion of your own must come first (e.g. `rescuemap convert --from-3dtk-frame`).
void apply_read_filters(PointCloud& cloud, const ReadOptions& options, ReadStats& stats);

struct WriteOptions {
  // kAscii / kBinary (little endian) apply to PLY and PCD; kBinaryBigEndian to PLY only;
  // kBinaryCompressed (LZF) to PCD only. Text formats (.3d .asc .xyz .txt) are always
  // ASCII and .bin always little-endian float32, whatever the encoding says.
  enum class Encoding { kAscii, kBinary, kBinaryBigEndian, kBinaryCompressed } encoding = Encoding::kBinary;
  // Writing .3d/.asc converts our frame back to 3DTK's (cm, left-handed) unless false.
  bool convert_3dtk_frame = true;
};

// Format by extension, temp file + rename. Throws InvalidArgument for an encoding
// the format cannot hold or an inconsistent cloud, IoError if the file system fails.
void write_cloud(const std::filesystem::path&, const PointCloud&, const WriteOptions& = {});

}  // namespace rescuemap
