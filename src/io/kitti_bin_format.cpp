// KITTI Velodyne scans (Geiger et al., "Vision meets Robotics: The KITTI Dataset",
// IJRR 2013, devkit readme): a headerless array of little-endian float32 records
// x y z reflectance, metres, sensor frame x forward, y left, z up (already ours).

#include <string>

#include "detail/binary.hpp"
#include "rescuemap/core/error.hpp"
#include "detail/formats.hpp"

namespace rescuemap::io_detail {

PointCloud parse_kitti_bin(std::span<const char> bytes, const std::string& name) {
  constexpr std::size_t kRecord = 16;
  if (bytes.empty()) throw ParseError(name, ParseError::Where::kByte, 0, "empty file");
  if (bytes.size() % kRecord != 0)
    throw ParseError(name, ParseError::Where::kByte, bytes.size() - bytes.size() % kRecord,
                     "truncated record: file size " + std::to_string(bytes.size()) +
                         " is not a multiple of 16 (float32 x y z intensity)");
  const std::size_t n = bytes.size() / kRecord;
  PointCloud cloud;
  cloud.points.resize(n);
  cloud.intensity.resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    const char* p = bytes.data() + i * kRecord;
    cloud.points[i] = Point3f(load<float>(p, false), load<float>(p + 4, false), load<float>(p + 8, false));
    cloud.intensity[i] = load<float>(p + 12, false);
  }
  return cloud;
}

std::string serialize_kitti_bin(const PointCloud& cloud) {
  std::string out;
  out.reserve(cloud.size() * 16);
  for (std::size_t i = 0; i < cloud.size(); ++i) {
    for (int a = 0; a < 3; ++a) store(out, cloud.points[i][a], false);
    store(out, cloud.has_intensity() ? cloud.intensity[i] : 0.0f, false);
  }
  return out;
}

}  // namespace rescuemap::io_detail
