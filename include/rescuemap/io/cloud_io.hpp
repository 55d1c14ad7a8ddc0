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
#include <string_view>
#include <vector>

#include <Eigen/Core>

#include "rescuemap/core/point_cloud.hpp"

namespace rescuemap {

enum class CloudFormat { kUos, kPly, kPcd, kXyz, kKittiBin };

// By extension (case-insensitive): .3d .asc -> kUos, .ply, .pcd, .xyz/.txt -> kXyz,
// .bin -> kKittiBin. Throws InvalidArgument for anything else.
CloudFormat cloud_format_from_path(const std::filesystem::path&);
const char* to_string(CloudFormat);  // "uos", "ply", "pcd", "xyz", "kitti_bin"

// The record layout of a headerless .bin cloud: little-endian float32 fields in record order.
// x, y, z are required; "intensity" (or "i", "reflectance") is kept; any other name (ring, r,
// g, b, time, _) is read past. KITTI is x,y,z,intensity (16 bytes); nuScenes x,y,z,intensity,ring
// (20); ScanNet-style x,y,z,r,g,b (24).
struct BinLayout {
  std::vector<std::string> fields = {"x", "y", "z", "intensity"};
  std::size_t stride = 0;  // bytes per record; 0 = 4 x fields.size(), else >= that (padding at the end)

  // "x,y,z,intensity,ring" or with an explicit stride "x,y,z,intensity@32". Throws InvalidArgument.
  static BinLayout parse(std::string_view spec);
  std::size_t record_bytes() const { return stride != 0 ? stride : 4 * fields.size(); }
  std::string to_string() const;  // the spec parse() reads back
  void validate() const;          // InvalidArgument unless x, y, z are there once each and stride fits
};

// Coordinate bound for callers that feed a mapper (map, serve): |coordinate| beyond it is not a
// laser return (1e30 from a broken driver), and the mapper's hash index covers +-209 km only at
// its default 0.2 m cells (search/incremental_index.hpp).
inline constexpr double kDefaultCoordinateBound = 1e5;  // m

struct ReadOptions {
  // 3DTK files (.3d/.asc) are left-handed centimetres: converted to our metres/right-handed frame unless false.
  bool convert_3dtk_frame = true;
  bool drop_zero = false;          // drop exact (0,0,0) points
  bool drop_non_finite = false;    // drop NaN/Inf points
  double min_range = 0.0;          // m (after conversion), keep r >= min_range; 0 = no lower bound
  double max_range = 0.0;          // m, keep r <= max_range; 0 = no upper bound
  // Drop points with |x|, |y| or |z| > max_abs_coordinate (m, after conversion and shift); 0 = no bound.
  double max_abs_coordinate = 0.0;
  // .xyz/.txt columns, e.g. {"x","y","z","nx","ny","nz"}; empty = from a header line naming them,
  // else by count (docs/io.md). Names: x y z, nx ny nz (normal_x ...), intensity (i, reflectance),
  // anything else (r g b, _) is read past.
  std::vector<std::string> columns;
  BinLayout bin_layout;  // .bin only
  // Double coordinates (docs/io.md, "Double precision"): with kAuto a cloud whose median point
  // lies far out (|c| > 1024 m, where float spacing is 0.12 mm and grows) is stored relative to a
  // per-cloud origin (whole metres, double; CloudCompare's "global shift"), reported in
  // ReadStats::origin; kFixed subtracts `origin`; kNone keeps float(file value).
  enum class Shift { kNone, kAuto, kFixed } shift = Shift::kNone;
  Eigen::Vector3d origin = Eigen::Vector3d::Zero();  // m, for kFixed

  // Throws InvalidArgument unless 0 <= min_range, 0 <= max_range and (max_range == 0 or min_range <= max_range).
  void validate() const;
};

// What the reader saw. Each dropped point is counted once, under the first rule
// it fails, in the order non-finite, zero, range.
struct ReadStats {
  std::size_t read = 0;  // points in the file
  std::size_t dropped_zero = 0, dropped_non_finite = 0, dropped_range = 0, dropped_out_of_bound = 0;
  std::size_t dropped() const { return dropped_zero + dropped_non_finite + dropped_range + dropped_out_of_bound; }
  CloudFormat format = CloudFormat::kUos;
  bool double_coordinates = false;  // the file held coordinates a float cannot hold exactly
  Eigen::Vector3d origin = Eigen::Vector3d::Zero();  // m, subtracted from every point (Shift)
  double max_float_error = 0.0;  // m, largest |file value - (origin + float point)| over all coordinates
  std::vector<std::string> warnings;  // what was accepted leniently or guessed (print them)
};

PointCloud read_cloud(const std::filesystem::path&, const ReadOptions& = {}, ReadStats* stats = nullptr);

// A cloud with its exact coordinates: `cloud` holds float points relative to `origin`;
// `xyz` the file's coordinates in double (absolute) when the file stored more than float holds,
// else empty. Writing it (write_cloud below) gives back exactly what was read.
struct PreciseCloud {
  PointCloud cloud;
  Eigen::Vector3d origin = Eigen::Vector3d::Zero();  // m
  std::vector<Eigen::Vector3d> xyz;                  // m, empty or one per point
};

// read_cloud() keeping doubles; Shift::kNone in `options` is taken as kAuto.
PreciseCloud read_cloud_precise(const std::filesystem::path&, const ReadOptions& = {}, ReadStats* stats = nullptr);

// The same parser on bytes already in memory (used by the fuzzers and by tests);
// `name` is used in error messages only.
PointCloud parse_cloud(std::span<const char> bytes, CloudFormat format, const std::string& name,
                       const ReadOptions& = {}, ReadStats* stats = nullptr);

// The ReadOptions filters (drop_zero, drop_non_finite, min/max_range) on a cloud already in
// memory, adding to `stats`; read_cloud() calls this after the 3DTK frame conversion. Use it
// when a frame conversion of your own must come first (e.g. `rescuemap convert --from-3dtk-frame`).
void apply_read_filters(PointCloud& cloud, const ReadOptions& options, ReadStats& stats);
// The same on a precise cloud (xyz kept alongside; ranges measured from the true coordinates).
void apply_read_filters(PreciseCloud& cloud, const ReadOptions& options, ReadStats& stats);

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
// Writes the exact coordinates: `xyz` if present, else origin + points, as double (PCD TYPE F
// SIZE 8, PLY double, shortest-round-trip text) when origin is not zero; .bin and a zero origin
// without `xyz` are written as write_cloud(cloud). .bin refuses a cloud that needs doubles.
void write_cloud(const std::filesystem::path&, const PreciseCloud&, const WriteOptions& = {});

}  // namespace rescuemap
