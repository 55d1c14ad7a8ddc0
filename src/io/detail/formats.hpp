#pragma once
// Internal: one parser and one serialiser per cloud format. cloud_io.cpp picks
// by format, converts frames, applies the coordinate shift and the ReadOptions
// filters.

#include <span>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "binary.hpp"
#include "rescuemap/core/point_cloud.hpp"
#include "rescuemap/io/cloud_io.hpp"

namespace rescuemap::io_detail {

// What a parser hands back: the float cloud, the file's coordinates in double when the file
// stored more than float holds (PCD TYPE F SIZE 8, PLY double, large text values; empty
// otherwise), and warnings about what it accepted leniently.
struct ParseResult {
  PointCloud cloud;
  std::vector<Eigen::Vector3d> xyz64;
  std::vector<std::string> warnings;

  bool keep64 = false;  // set by the parser before the first point when the coordinates are double

  void add_xyz(double x, double y, double z) {
    if (keep64) xyz64.emplace_back(x, y, z);
    cloud.points.emplace_back(narrow_to_float(x), narrow_to_float(y), narrow_to_float(z));
  }
};

// uos (.3d/.asc) and XYZ share one text parser: "x y z [more columns]" per line, '#' comments,
// an optional first line that is not a point (3DTK's "360 x 225" header). Coordinates as written.
// uos: a 4th column is reflectance (3DTK's uosr). XYZ: the columns come from
// ReadOptions::columns, else from a header line naming them, else by count (docs/io.md).
void parse_xyz_text(std::span<const char> bytes, const std::string& name, bool uos, const ReadOptions& options,
                    ParseResult& out);
std::string serialize_xyz_text(const PointCloud& cloud, const std::vector<Eigen::Vector3d>* xyz64);

void parse_ply(std::span<const char> bytes, const std::string& name, ParseResult& out);
std::string serialize_ply(const PointCloud& cloud, WriteOptions::Encoding encoding,
                          const std::vector<Eigen::Vector3d>* xyz64);

void parse_pcd(std::span<const char> bytes, const std::string& name, ParseResult& out);
std::string serialize_pcd(const PointCloud& cloud, WriteOptions::Encoding encoding,
                          const std::vector<Eigen::Vector3d>* xyz64);

void parse_kitti_bin(std::span<const char> bytes, const std::string& name, const BinLayout& layout,
                     ParseResult& out);
std::string serialize_kitti_bin(const PointCloud& cloud);

}  // namespace rescuemap::io_detail
