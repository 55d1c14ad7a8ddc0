#pragma once
// A 3D point cloud: float xyz in metres, with optional per-point attributes that
// some formats carry (intensity, normals). Points are float to halve memory and
// bandwidth in the nearest-neighbour search; poses are always double.

#include <cstddef>
#include <vector>

#include <Eigen/Core>

namespace rescuemap {

using Point3f = Eigen::Vector3f;  // 12 bytes, not over-aligned: safe in std::vector

struct PointCloud {
  std::vector<Point3f> points;
  std::vector<float> intensity;  // empty, or one value per point
  std::vector<Point3f> normals;  // empty, or one unit normal per point

  std::size_t size() const { return points.size(); }
  bool empty() const { return points.empty(); }
  bool has_intensity() const { return !intensity.empty(); }
  bool has_normals() const { return !normals.empty(); }

  void reserve(std::size_t n) { points.reserve(n); }
  void clear() {
    points.clear();
    intensity.clear();
    normals.clear();
  }
  // Throws InvalidArgument if an attribute array is neither empty nor of size().
  void check_consistent() const;
  // Keeps only the points whose keep[i] is true, attributes alongside.
  void filter(const std::vector<bool>& keep);
};

// Axis-aligned bounding box of a cloud (min, max). Empty cloud: both zero.
struct BoundingBox {
  Eigen::Vector3d min = Eigen::Vector3d::Zero();
  Eigen::Vector3d max = Eigen::Vector3d::Zero();
};
BoundingBox bounding_box(const PointCloud& cloud);

}  // namespace rescuemap
