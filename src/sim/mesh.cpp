#include "rescuemap/sim/mesh.hpp"

#include <algorithm>

namespace rescuemap {

void TriangleMesh::add_triangle(const Eigen::Vector3f& a, const Eigen::Vector3f& b, const Eigen::Vector3f& c,
                                Surface s, std::int32_t tg) {
  const auto base = static_cast<std::uint32_t>(vertices.size());
  vertices.push_back(a);
  vertices.push_back(b);
  vertices.push_back(c);
  triangles.push_back({base, base + 1, base + 2});
  surface.push_back(s);
  tag.push_back(tg);
}

void TriangleMesh::add_quad(const Eigen::Vector3f& a, const Eigen::Vector3f& b, const Eigen::Vector3f& c,
                            const Eigen::Vector3f& d, Surface s, std::int32_t tg) {
  add_triangle(a, b, c, s, tg);
  add_triangle(a, c, d, s, tg);
}

void TriangleMesh::add_box(const Eigen::Vector3f& lo, const Eigen::Vector3f& hi, Surface s, std::int32_t tg) {
  auto P = [&](int ix, int iy, int iz) {
    return Eigen::Vector3f(ix ? hi.x() : lo.x(), iy ? hi.y() : lo.y(), iz ? hi.z() : lo.z());
  };
  add_quad(P(0, 0, 0), P(1, 0, 0), P(1, 1, 0), P(0, 1, 0), s, tg);  // bottom
  add_quad(P(0, 0, 1), P(1, 0, 1), P(1, 1, 1), P(0, 1, 1), s, tg);  // top
  add_quad(P(0, 0, 0), P(1, 0, 0), P(1, 0, 1), P(0, 0, 1), s, tg);  // -y
  add_quad(P(0, 1, 0), P(1, 1, 0), P(1, 1, 1), P(0, 1, 1), s, tg);  // +y
  add_quad(P(0, 0, 0), P(0, 1, 0), P(0, 1, 1), P(0, 0, 1), s, tg);  // -x
  add_quad(P(1, 0, 0), P(1, 1, 0), P(1, 1, 1), P(1, 0, 1), s, tg);  // +x
}

void TriangleMesh::add_wedge(float x0, float x1, float y0, float y1, float z0, float height, int axis, bool rising,
                             Surface s) {
  // Height of the top at the four corners (c00 = (x0,y0), c10 = (x1,y0), ...).
  auto h = [&](int ix, int iy) {
    const int along = axis == 0 ? ix : iy;
    const int high = rising ? along : 1 - along;
    return z0 + (high ? height : 0.0f);
  };
  auto top = [&](int ix, int iy) { return Eigen::Vector3f(ix ? x1 : x0, iy ? y1 : y0, h(ix, iy)); };
  auto bot = [&](int ix, int iy) { return Eigen::Vector3f(ix ? x1 : x0, iy ? y1 : y0, z0); };
  add_quad(top(0, 0), top(1, 0), top(1, 1), top(0, 1), s);  // the slope
  // Side faces: a quad where both top corners are above the base, a triangle where one is not.
  auto side = [&](int ax, int ay, int bx, int by) {
    const bool ha = h(ax, ay) > z0, hb = h(bx, by) > z0;
    if (ha && hb)
      add_quad(bot(ax, ay), bot(bx, by), top(bx, by), top(ax, ay), s);
    else if (ha)
      add_triangle(bot(ax, ay), bot(bx, by), top(ax, ay), s);
    else if (hb)
      add_triangle(bot(ax, ay), bot(bx, by), top(bx, by), s);
  };
  side(0, 0, 1, 0);
  side(1, 0, 1, 1);
  side(1, 1, 0, 1);
  side(0, 1, 0, 0);
}

float squared_distance_to_triangle(const TriangleMesh& mesh, std::size_t tri, const Eigen::Vector3f& p) {
  const Eigen::Vector3f a = mesh.vertex(tri, 0), b = mesh.vertex(tri, 1), c = mesh.vertex(tri, 2);
  const Eigen::Vector3f ab = b - a, ac = c - a, ap = p - a;
  const float d1 = ab.dot(ap), d2 = ac.dot(ap);
  if (d1 <= 0 && d2 <= 0) return ap.squaredNorm();
  const Eigen::Vector3f bp = p - b;
  const float d3 = ab.dot(bp), d4 = ac.dot(bp);
  if (d3 >= 0 && d4 <= d3) return bp.squaredNorm();
  const float vc = d1 * d4 - d3 * d2;
  if (vc <= 0 && d1 >= 0 && d3 <= 0) return (p - (a + ab * (d1 / (d1 - d3)))).squaredNorm();
  const Eigen::Vector3f cp = p - c;
  const float d5 = ab.dot(cp), d6 = ac.dot(cp);
  if (d6 >= 0 && d5 <= d6) return cp.squaredNorm();
  const float vb = d5 * d2 - d1 * d6;
  if (vb <= 0 && d2 >= 0 && d6 <= 0) return (p - (a + ac * (d2 / (d2 - d6)))).squaredNorm();
  const float va = d3 * d6 - d5 * d4;
  if (va <= 0 && (d4 - d3) >= 0 && (d5 - d6) >= 0)
    return (p - (b + (c - b) * ((d4 - d3) / ((d4 - d3) + (d5 - d6))))).squaredNorm();
  const float denom = 1.0f / (va + vb + vc);
  const float v = vb * denom, w = vc * denom;
  return (p - (a + ab * v + ac * w)).squaredNorm();
}

}  // namespace rescuemap
