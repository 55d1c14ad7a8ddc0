// The BVH against brute force: same nearest hit for random rays on a random
// triangle soup and on the arena.

#include <limits>

#include <Eigen/Geometry>
#include <gtest/gtest.h>

#include "rescuemap/sensor/rng.hpp"
#include "rescuemap/sim/arena.hpp"
#include "rescuemap/sim/bvh.hpp"

using namespace rescuemap;

namespace {

RayHit brute_force(const TriangleMesh& m, const Eigen::Vector3f& o, const Eigen::Vector3f& d, float t_max) {
  RayHit best;
  best.t = t_max;
  bool any = false;
  for (std::size_t i = 0; i < m.size(); ++i) {
    // Plane intersection, then the barycentric inside test.
    const Eigen::Vector3f a = m.vertex(i, 0), b = m.vertex(i, 1), c = m.vertex(i, 2);
    const Eigen::Vector3f n = (b - a).cross(c - a);
    const float denom = n.dot(d);
    if (std::abs(denom) < 1e-12f) continue;
    const float t = n.dot(a - o) / denom;
    if (!(t > 1e-5f && t < best.t)) continue;
    const Eigen::Vector3f p = o + t * d;
    const bool inside = n.dot((b - a).cross(p - a)) >= 0 && n.dot((c - b).cross(p - b)) >= 0 &&
                        n.dot((a - c).cross(p - c)) >= 0;
    if (!inside) continue;
    best.t = t;
    best.triangle = static_cast<std::uint32_t>(i);
    any = true;
  }
  if (!any) best.t = std::numeric_limits<float>::infinity();
  return best;
}

Eigen::Vector3f random_unit(Rng& rng) {
  Eigen::Vector3f v(static_cast<float>(rng.normal()), static_cast<float>(rng.normal()),
                    static_cast<float>(rng.normal()));
  return v.normalized();
}

}  // namespace

TEST(Bvh, MatchesBruteForceOnRandomTriangles) {
  Rng rng(11);
  TriangleMesh m;
  for (int i = 0; i < 600; ++i) {
    const Eigen::Vector3f c(static_cast<float>(rng.uniform(-5, 5)), static_cast<float>(rng.uniform(-5, 5)),
                            static_cast<float>(rng.uniform(-5, 5)));
    const float s = static_cast<float>(rng.uniform(0.05, 1.0));
    m.add_triangle(c + s * random_unit(rng), c + s * random_unit(rng), c + s * random_unit(rng), Surface::kClutter);
  }
  const Bvh bvh(m);
  EXPECT_EQ(bvh.num_triangles(), m.size());
  int hits = 0;
  for (int i = 0; i < 3000; ++i) {
    const Eigen::Vector3f o(static_cast<float>(rng.uniform(-6, 6)), static_cast<float>(rng.uniform(-6, 6)),
                            static_cast<float>(rng.uniform(-6, 6)));
    const Eigen::Vector3f d = random_unit(rng);
    const float t_max = i % 3 == 0 ? 2.0f : std::numeric_limits<float>::infinity();
    const RayHit a = bvh.intersect(o, d, t_max);
    const RayHit b = brute_force(m, o, d, t_max);
    ASSERT_EQ(a.hit(), b.hit()) << "ray " << i;
    if (a.hit()) {
      ++hits;
      ASSERT_NEAR(a.t, b.t, 1e-4f) << "ray " << i;
    }
  }
  EXPECT_GT(hits, 300);
}

TEST(Bvh, MatchesBruteForceInTheArena) {
  const Arena arena = build_arena(ArenaParams{}, 3);
  Rng rng(5);
  for (int i = 0; i < 1500; ++i) {
    const Eigen::Vector3f o(static_cast<float>(rng.uniform(-1.1, 7.1)), static_cast<float>(rng.uniform(-1.1, 3.5)),
                            static_cast<float>(rng.uniform(0.05, 1.0)));
    const Eigen::Vector3f d = random_unit(rng);
    const RayHit a = arena.bvh.intersect(o, d, 6.0f);
    const RayHit b = brute_force(arena.mesh, o, d, 6.0f);
    ASSERT_EQ(a.hit(), b.hit()) << "ray " << i;
    if (a.hit()) {
      ASSERT_NEAR(a.t, b.t, 1e-4f) << "ray " << i;
    }
  }
}

TEST(Bvh, EmptyMeshNeverHits) {
  const Bvh bvh{TriangleMesh{}};
  EXPECT_FALSE(bvh.intersect(Eigen::Vector3f::Zero(), Eigen::Vector3f::UnitX()).hit());
}
