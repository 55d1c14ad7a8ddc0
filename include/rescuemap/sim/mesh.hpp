#pragma once
// Arena geometry as a triangle soup with a surface label per triangle.

#include <array>
#include <cstdint>
#include <vector>

#include <Eigen/Core>

namespace rescuemap {

// What a triangle belongs to (for tests, fiducial scoring and colouring).
enum class Surface : std::uint8_t { kFloor, kWall, kBlock, kStepfield, kRamp, kStairs, kLevel2, kClutter, kFiducial };

struct TriangleMesh {
  std::vector<Eigen::Vector3f> vertices;
  std::vector<std::array<std::uint32_t, 3>> triangles;
  std::vector<Surface> surface;   // one per triangle
  std::vector<std::int32_t> tag;  // one per triangle: fiducial index, or -1

  std::size_t size() const { return triangles.size(); }
  void add_triangle(const Eigen::Vector3f& a, const Eigen::Vector3f& b, const Eigen::Vector3f& c, Surface s,
                    std::int32_t tg = -1);
  // Quad a-b-c-d (in order around its edge) as two triangles.
  void add_quad(const Eigen::Vector3f& a, const Eigen::Vector3f& b, const Eigen::Vector3f& c,
                const Eigen::Vector3f& d, Surface s, std::int32_t tg = -1);
  // Axis-aligned box, all six faces.
  void add_box(const Eigen::Vector3f& lo, const Eigen::Vector3f& hi, Surface s, std::int32_t tg = -1);
  // A wedge over the rectangle [x0,x1]×[y0,y1] on the plane z = z0: its top
  // rises linearly from z0 to z0 + height along +x (axis 0) or +y (axis 1);
  // `rising` false makes it fall instead. Sides and the high end are closed.
  void add_wedge(float x0, float x1, float y0, float y1, float z0, float height, int axis, bool rising, Surface s);

  Eigen::Vector3f vertex(std::size_t tri, int k) const { return vertices[triangles[tri][static_cast<std::size_t>(k)]]; }
};

// Exact squared distance from p to triangle `tri` (Ericson, Real-Time Collision Detection §5.1.5).
float squared_distance_to_triangle(const TriangleMesh& mesh, std::size_t tri, const Eigen::Vector3f& p);

}  // namespace rescuemap
