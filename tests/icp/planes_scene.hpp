#pragma once
// A scene of three planes and a box top, sampled at random, and a source seen from a
// moved pose (noise-free): the GICP and VGICP tests register the one onto the other.
// `scale` multiplies every length (1 = metres, 1e-3 = millimetres).

#include <cstdint>
#include <random>
#include <vector>

#include "rescuemap/core/rotation.hpp"
#include "rescuemap/core/transform.hpp"
#include "rescuemap/search/kdtree.hpp"

namespace rescuemap::test_scenes {

struct PlanesScene {
  std::vector<Point3f> target, source;
  Transform T_true;  // T_target_source
  KdTree index;      // over target
};

inline void fill_planes_scene(PlanesScene& s, std::uint64_t seed, double scale) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<float> u(0.0f, 1.0f);
  auto sample = [&](int n) {
    std::vector<Point3f> pts;
    for (int i = 0; i < n; ++i) {
      const float a = u(rng) * 2.0f, b = u(rng) * 1.5f;
      Point3f p;
      switch (i % 4) {
        case 0: p = {a, b, 0.0f}; break;
        case 1: p = {a, 0.0f, b * 0.8f}; break;
        case 2: p = {0.0f, b, a * 0.6f}; break;
        default: p = {0.8f + 0.4f * u(rng), 0.5f + 0.4f * u(rng), 0.4f}; break;
      }
      pts.push_back((p.cast<double>() * scale).cast<float>());
    }
    return pts;
  };
  s.target = sample(12000);
  s.T_true = make_transform(rotation_from_rpy(0.03, -0.02, 0.06), Eigen::Vector3d(0.08, -0.05, 0.03) * scale);
  const Transform inv = s.T_true.inverse();
  for (const auto& p : sample(4000)) s.source.push_back((inv * p.cast<double>()).cast<float>());
  s.index.build(s.target);
}

}  // namespace rescuemap::test_scenes
