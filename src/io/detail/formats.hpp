#pragma once
// Internal: one parser and one serialiser per cloud format. cloud_io.cpp picks
// by format, converts frames and applies the ReadOptions filters.

#include <span>
#include <string>

#include "rescuemap/core/point_cloud.hpp"
#include "rescuemap/io/cloud_io.hpp"

namespace rescuemap::io_detail {

// uos (.3d/.asc) and XYZ share one text parser: "x y z [intensity ...]" per line, '#' comments,
// an optional first line that is not a point (3DTK's "360 x 225" header). Coordinates as written.
PointCloud parse_xyz_text(std::span<const char> bytes, const std::string& name);
std::string serialize_xyz_text(const PointCloud& cloud);

PointCloud parse_ply(std::span<const char> bytes, const std::string& name);
std::string serialize_ply(const PointCloud& cloud, WriteOptions::Encoding encoding);

PointCloud parse_pcd(std::span<const char> bytes, const std::string& name);
std::string serialize_pcd(const PointCloud& cloud, WriteOptions::Encoding encoding);

PointCloud parse_kitti_bin(std::span<const char> bytes, const std::string& name);
std::string serialize_kitti_bin(const PointCloud& cloud);

}  // namespace rescuemap::io_detail
