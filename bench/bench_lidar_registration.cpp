// Registration accuracy and speed on simulated 32-ring LiDAR pairs (issue 13):
// point-to-point (svd), point-to-plane and GICP on the same pairs, against the
// simulator's ground truth. Each pair: the sensor 0.6 m above a stop of the
// default robot run, and a second turn 0.5 m further along the heading and
// turned 1° about z; 2 cm range noise, invalid returns kept at (0, 0, 0)
// unless drop_invalid is 1. The scene is the rescue arena or the same layout
// scaled to an outdoor-sized yard (x4 lengths: 24 x 17 m, 4 m walls).
// Usage: bench_lidar_registration [seeds=20] [scene=0 arena | 1 outdoor] [threads=1] [drop_invalid=0]
//                                  [max_dist=1.0] [iterations=50] [voxel=0] [write_prefix]
// voxel > 0 (m) reduces both turns to one centroid per cube before registering, as the
// mapper reduces every scan and small_gicp / KISS-ICP their frames: the ring pattern then
// no longer weights the ground near the sensor (where the rings are dense) above the far
// walls, and every covariance comes from a neighbourhood about k voxels wide instead of a
// few centimetres of one noisy ring line; the time then includes the reduction.
// With write_prefix nothing is registered: with seeds = 1 the pair is written as
// PREFIX_target.xyz, PREFIX_source.xyz and PREFIX_T_target_source.txt (4x4) for bench-nns;
// with seeds > 1 every pair s as PREFIX_<s>_target.xyz, ... (the peer comparison,
// bench/peers/run_gicp_vs_open3d.sh).

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <exception>
#include <fstream>
#include <numbers>
#include <string>
#include <vector>

#include "rescuemap/core/rotation.hpp"
#include "rescuemap/icp/icp.hpp"
#include "rescuemap/icp/normals.hpp"
#include "rescuemap/io/cloud_io.hpp"
#include "rescuemap/mapping/voxel_reduce.hpp"
#include "rescuemap/search/kdtree.hpp"
#include "rescuemap/sim/lidar_simulator.hpp"
#include "rescuemap/sim/robot_run.hpp"
#include "bench_args.hpp"
#include "sim_scenes.hpp"
#include "bench_stats.hpp"

using namespace rescuemap;
using rescuemap::bench::median;
using rescuemap::bench::now_s;

namespace {

struct Row {
  std::vector<double> t_err, r_err, ms;
  int converged = 0;
};

}  // namespace

int run(int argc, char** argv);

int main(int argc, char** argv) { return bench::guarded_main(argc, argv, run); }

int run(int argc, char** argv) {
  const int seeds = bench::positional(argc, argv, 1, "seeds", 20, 1, 1000);
  const int scene = bench::positional(argc, argv, 2, "scene", 0, 0, 1);
  const int threads = bench::positional(argc, argv, 3, "threads", 1, 1, 256);
  const int drop_invalid = bench::positional(argc, argv, 4, "drop_invalid", 0, 0, 1);
  const double max_dist = bench::positional(argc, argv, 5, "max_dist", 1.0, 1e-3, 100.0);
  const int iterations = bench::positional(argc, argv, 6, "iterations", 50, 1, 10000);
  VoxelParams voxel;
  voxel.size = bench::positional(argc, argv, 7, "voxel", 0.0, 0.0, 10.0);

  SimulationParams sim;
  if (scene == 1) {
    sim.arena = bench::outdoor_yard();
    sim.path.stop_spacing_m = 4.0;
  }
  const RobotRun run(sim, 1);
  SpinningLidarParams lidar;  // 32 rings, 0.2° azimuth step, 2 cm noise, invalid kept
  lidar.keep_invalid = drop_invalid == 0;
  const Transform T_robot_lidar = make_transform(Eigen::Matrix3d::Identity(), Eigen::Vector3d(0.0, 0.0, 0.6));
  const Transform delta = make_transform(rotation_from_rpy(0.0, 0.0, std::numbers::pi / 180.0), Eigen::Vector3d(0.5, 0.0, 0.0));

  // BENCH_COV_K / BENCH_COV_EPS: GICP's neighbourhood and plane regularisation (CovarianceParams);
  // BENCH_KERNEL=huber|geman-mcclure: every minimiser with that kernel (scale from the data).
  CovarianceParams covariance;
  if (const char* v = std::getenv("BENCH_COV_K")) covariance.k = bench::parse_number<int>(v, "BENCH_COV_K", 3, 1000);
  if (const char* v = std::getenv("BENCH_COV_EPS"))
    covariance.epsilon = bench::parse_number<double>(v, "BENCH_COV_EPS", 1e-9, 1.0);

  const char* names[] = {"svd", "plane", "gicp", "vgicp"};
  Row rows[4];
  std::size_t points = 0, invalid = 0;
  for (int s = 0; s < seeds; ++s) {
    const std::size_t stop = static_cast<std::size_t>(s) * 3 % run.num_stops();
    const Transform T_world_a = run.true_pose(stop) * T_robot_lidar;
    const Transform T_world_b = T_world_a * delta;
    const PointCloud a_raw = simulate_lidar_turn(run.arena(), T_world_a, lidar, 100 + s, 0, 2);
    const PointCloud b_raw = simulate_lidar_turn(run.arena(), T_world_b, lidar, 100 + s, 1, 2);
    points += b_raw.size();
    invalid += static_cast<std::size_t>(std::count(b_raw.points.begin(), b_raw.points.end(), Point3f::Zero()));
    const Transform T_true = delta;  // T_a_b
    if (argc > 8) {
      const std::string prefix = seeds == 1 ? std::string(argv[8]) : std::string(argv[8]) + "_" + std::to_string(s);
      write_cloud(prefix + "_target.xyz", voxel_reduce(a_raw, voxel));
      write_cloud(prefix + "_source.xyz", voxel_reduce(b_raw, voxel));
      std::ofstream f(prefix + "_T_target_source.txt");
      f.precision(17);
      f << T_true.matrix() << "\n";
      std::printf("wrote %s_{target,source}.xyz and %s_T_target_source.txt\n", prefix.c_str(), prefix.c_str());
      if (s + 1 == seeds) return 0;
      continue;
    }
    for (int m = 0; m < 4; ++m) {
      IcpParams p;
      p.minimizer = minimizer_from_name(names[m]);
      p.max_dist = max_dist;
      p.max_iterations = iterations;
      p.threads = threads;
      p.covariance = covariance;
      // BENCH_KERNEL: a robust kernel with its scale estimated per iteration (docs/icp.md).
      if (const char* k = std::getenv("BENCH_KERNEL")) p.kernel = robust_kernel_from_name(k);
      const double t0 = now_s();
      // Everything a user pays for per pair: the reduction, index, normals or covariances, ICP.
      const PointCloud a = voxel_reduce(a_raw, voxel);
      const PointCloud b = voxel_reduce(b_raw, voxel);
      KdTree tree;
      tree.build(a.points);
      std::vector<Point3f> normals;
      if (p.minimizer == MinimizerKind::kPointToPlane) {
        NormalParams np;
        np.threads = threads;
        normals = estimate_normals(a.points, tree, np);
      }
      RegistrationTarget t;
      t.index = &tree;
      t.points = a.points;
      t.normals = normals;
      const IcpResult r = icp(t, b.points, Transform::Identity(), p);
      const double ms = 1e3 * (now_s() - t0);
      rows[m].t_err.push_back((r.T_target_source.translation() - T_true.translation()).norm());
      rows[m].r_err.push_back(rotation_angle(T_true.inverse() * r.T_target_source) * 180.0 / std::numbers::pi);
      rows[m].ms.push_back(ms);
      rows[m].converged += r.converged ? 1 : 0;
    }
  }
  std::printf("%s, %d pairs, %.0f points per turn (%.1f %% invalid at the origin), voxel %.3f m, max_dist %.2f m, "
              "%d threads\n",
              scene == 1 ? "outdoor yard" : "arena", seeds, static_cast<double>(points) / seeds,
              100.0 * static_cast<double>(invalid) / static_cast<double>(points), voxel.size, max_dist, threads);
  std::printf("%-8s %12s %12s %12s %12s %10s\n", "minimiser", "median_cm", "p90_cm", "median_deg", "median_ms",
              "converged");
  for (int m = 0; m < 4; ++m) {
    std::vector<double> t = rows[m].t_err;
    std::sort(t.begin(), t.end());
    const double p90 = t[std::min(t.size() - 1, static_cast<std::size_t>(0.9 * static_cast<double>(t.size())))];
    std::printf("%-8s %12.2f %12.2f %12.3f %12.1f %7d/%d\n", names[m], 100.0 * median(rows[m].t_err), 100.0 * p90,
                median(rows[m].r_err), median(rows[m].ms), rows[m].converged, seeds);
  }
  return 0;
}
