// Headerless binary clouds (.bin). The default layout is KITTI's Velodyne scans
// (Geiger et al., "Vision meets Robotics: The KITTI Dataset", IJRR 2013, devkit
// readme): little-endian float32 records x y z reflectance, metres, sensor frame
// x forward, y left, z up (already ours). Other recorders use other records
// (nuScenes adds a ring index: 5 floats; ScanNet-style dumps x y z r g b: 6), and
// nothing in the file says which: ReadOptions::bin_layout says, and a file whose
// size or values do not fit the layout is refused rather than read as garbage.

#include <cmath>
#include <string>

#include "detail/binary.hpp"
#include "detail/formats.hpp"
#include "rescuemap/core/error.hpp"

namespace rescuemap::io_detail {

namespace {

// A laser return is finite and within kPlausible of the sensor; a layout that reads more than
// kBadShare of the records outside that is the wrong layout (e.g. a 20-byte nuScenes file read
// as KITTI puts ring numbers and shifted fields into x y z and intensity).
constexpr double kPlausible = 1e5;  // m (ReadOptions' kDefaultCoordinateBound)
constexpr double kBadShare = 0.01;

int find_field(const BinLayout& l, std::initializer_list<const char*> names) {
  for (std::size_t i = 0; i < l.fields.size(); ++i)
    for (const char* n : names)
      if (l.fields[i] == n) return static_cast<int>(i);
  return -1;
}

}  // namespace

void parse_kitti_bin(std::span<const char> bytes, const std::string& name, const BinLayout& layout,
                     ParseResult& out) {
  layout.validate();
  const std::size_t record = layout.record_bytes();
  const std::string what = "layout " + layout.to_string() + ", " + std::to_string(record) + " bytes per point";
  if (bytes.empty()) throw ParseError(name, ParseError::Where::kByte, 0, "empty file");
  if (bytes.size() % record != 0)
    throw ParseError(name, ParseError::Where::kByte, bytes.size() - bytes.size() % record,
                     "truncated record: file size " + std::to_string(bytes.size()) + " is not a multiple of " +
                         std::to_string(record) + " (" + what + "); other recorders need --bin-layout");
  const std::size_t n = bytes.size() / record;
  const int ix = find_field(layout, {"x"}), iy = find_field(layout, {"y"}), iz = find_field(layout, {"z"});
  const int ii = find_field(layout, {"intensity", "i", "reflectance"});
  PointCloud& cloud = out.cloud;
  cloud.points.resize(n);
  if (ii >= 0) cloud.intensity.resize(n);
  std::size_t bad = 0, bad_intensity = 0;
  for (std::size_t k = 0; k < n; ++k) {
    const char* p = bytes.data() + k * record;
    const Point3f q(load<float>(p + 4 * ix, false), load<float>(p + 4 * iy, false), load<float>(p + 4 * iz, false));
    cloud.points[k] = q;
    if (!q.allFinite() || q.cwiseAbs().maxCoeff() > kPlausible) ++bad;
    if (ii >= 0) {
      const float v = load<float>(p + 4 * ii, false);
      cloud.intensity[k] = v;
      if (!std::isfinite(v) || v < 0.0f) ++bad_intensity;  // reflectance/intensity is never negative
    }
  }
  auto too_many = [&](std::size_t b) { return static_cast<double>(b) > kBadShare * static_cast<double>(n); };
  if (too_many(bad) || too_many(bad_intensity))
    throw ParseError(name, ParseError::Where::kByte, 0,
                     "values implausible for " + what + ": " + std::to_string(bad) + " of " + std::to_string(n) +
                         " points non-finite or beyond 100 km, " + std::to_string(bad_intensity) +
                         " with a negative or non-finite intensity; wrong --bin-layout? (KITTI x,y,z,intensity; "
                         "nuScenes x,y,z,intensity,ring; ScanNet-style x,y,z,r,g,b)");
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
