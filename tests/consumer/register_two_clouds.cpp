// The consumer check of the installed package: builds a synthetic room, moves a
// second sampling of it by a known transform, writes and reads it back through
// rescuemap::io, registers the two clouds with ICP from rescuemap::rescuemap and
// exits 0 only if ICP recovers the transform: from 14 cm and 5° off to within
// 3 mm and 0.1° (measured: 1.0 mm, 0.03°; the two samplings of the room differ,
// so the error does not go to zero). The file goes to the current directory
// (the consumer's build folder).

#include <cmath>
#include <cstdio>
#include <numbers>
#include <random>
#include <vector>

#include "rescuemap/core/rotation.hpp"
#include "rescuemap/core/transform.hpp"
#include "rescuemap/icp/icp.hpp"
#include "rescuemap/io/cloud_io.hpp"
#include "rescuemap/search/factory.hpp"

using namespace rescuemap;

namespace {
// Floor, two walls and a box in a 2 m x 1.5 m corner.
std::vector<Point3f> room(std::mt19937_64& rng, int n) {
  std::uniform_real_distribution<float> u(0.0f, 1.0f);
  std::vector<Point3f> pts;
  for (int i = 0; i < n; ++i) {
    const float a = u(rng) * 2.0f, b = u(rng) * 1.5f;
    switch (i % 4) {
      case 0: pts.emplace_back(a, b, 0.0f); break;
      case 1: pts.emplace_back(a, 0.0f, b * 0.8f); break;
      case 2: pts.emplace_back(0.0f, b, a * 0.6f); break;
      default: pts.emplace_back(0.8f + 0.4f * u(rng), 0.5f + 0.4f * u(rng), 0.4f); break;
    }
  }
  return pts;
}
}  // namespace

int main() {
  std::mt19937_64 rng(7);
  const std::vector<Point3f> target = room(rng, 20000);
  const Transform T_true = make_transform(rotation_from_rpy(0.03, -0.02, 0.08), Eigen::Vector3d(0.12, -0.07, 0.03));
  PointCloud source;
  for (const Point3f& p : room(rng, 5000)) source.points.push_back((T_true.inverse() * p.cast<double>()).cast<float>());
  write_cloud("consumer_source.ply", source);
  const PointCloud loaded = read_cloud("consumer_source.ply");

  auto index = make_nn_index("kdtree");
  index->build(target);
  RegistrationTarget t;
  t.index = index.get();
  t.points = target;
  IcpParams params;
  params.max_dist = 0.3;
  params.shrink = 0.9;
  params.min_dist = 0.02;
  params.max_iterations = 100;
  const IcpResult r = icp(t, loaded.points, Transform::Identity(), params);

  const Transform err = T_true.inverse() * r.T_target_source;
  const double t_err_mm = err.translation().norm() * 1000.0;
  const double r_err_deg = rotation_angle(err) * 180.0 / std::numbers::pi;
  std::printf("consumer: %zu + %zu points, %d iterations, error %.3f mm / %.4f deg\n", target.size(),
              loaded.points.size(), r.iterations, t_err_mm, r_err_deg);
  const bool ok = loaded.points.size() == source.points.size() && t_err_mm < 3.0 && r_err_deg < 0.1;
  std::puts(ok ? "consumer: OK" : "consumer: FAILED");
  return ok ? 0 : 1;
}
