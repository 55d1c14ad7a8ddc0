// bench_icp: ICP speed on the 3DTK example pair, scan001 -> scan000
// (81,360 points each), from the .pose guess, maximum distance 0.25 m, exactly
// 50 iterations (epsilon 0), rescuemap at 1 and 2 threads and with several
// backends. Timings include building the target index (as the peers'
// figures in bench_icp_peers do). Medians of --runs runs.
//
//   build/<dir>/bench/bench_icp [--data DIR] [--runs N] [--filter] [--iterations N]
//
// The peers (PCL, Open3D) are in bench/peers/bench_icp_peers.cpp, a separate
// optional target (their Debian builds need other compile flags).

#include <algorithm>
#include <chrono>
#include <ctime>
#include <cstdlib>
#include <filesystem>
#include <limits>
#include <string>
#include <vector>

#include <fmt/core.h>

#include "rescuemap/core/transform.hpp"
#include "rescuemap/icp/icp.hpp"
#include "rescuemap/io/cloud_io.hpp"
#include "rescuemap/io/pose_io.hpp"
#include "rescuemap/search/factory.hpp"
#include "rescuemap/search/kdtree.hpp"
#include "bench_args.hpp"
#include "bench_stats.hpp"

namespace {
using rescuemap::bench::median;

using namespace rescuemap;
namespace fs = std::filesystem;


double median_nn(const NearestNeighborIndex& index, const std::vector<Point3f>& source, const Transform& T) {
  std::vector<Point3f> moved = source;
  transform_in_place(T, moved);
  std::vector<Neighbor> nn(moved.size());
  index.nearest_batch(moved, std::numeric_limits<float>::infinity(), nn, 1);
  std::vector<double> d;
  for (const auto& n : nn) d.push_back(std::sqrt(n.sq_dist));
  return median(d);
}

}  // namespace

int main(int argc, char** argv) {
  fs::path data = fs::path(RESCUEMAP_BENCH_DATA_DIR) / "3dtk_dat";
  int runs = 5, iterations = 50;
  bool filter = false;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--data" && i + 1 < argc) data = argv[++i];
    else if (a == "--runs" && i + 1 < argc) runs = rescuemap::bench::parse_number(argv[++i], "--runs", 1, 1000);
    else if (a == "--iterations" && i + 1 < argc) iterations = rescuemap::bench::parse_number(argv[++i], "--iterations", 1, 100000);
    else if (a == "--filter") filter = true;
    else {
      fmt::print(stderr, "usage: bench_icp [--data DIR(3dtk_dat)] [--runs N(5)] [--iterations N(50)] [--filter]\n"
                         "  --filter keeps 0.48 m <= range <= 30 m (drops the max-range 'no return' points)\n");
      return 2;
    }
  }
  ReadOptions ro;
  if (filter) {
    ro.min_range = 0.48;
    ro.max_range = 30.0;
  }
  const PointCloud target = read_cloud(data / "scan000.3d", ro);
  const PointCloud source = read_cloud(data / "scan001.3d", ro);
  const Transform T_init = read_pose(data / "scan000.pose").inverse() * read_pose(data / "scan001.pose");
  fmt::print("bench_icp: scan001 -> scan000, {} -> {} points, 0.25 m, {} iterations, {} runs (median)\n",
             source.size(), target.size(), iterations, runs);
  // cpu_ms: process CPU time (all threads), the load-independent figure on a shared machine.
  fmt::print("{:<24} {:>7} {:>10} {:>10} {:>10} {:>10} {:>11} {:>9}\n", "method", "threads", "total_ms", "cpu_ms",
             "build_ms", "icp_ms", "median_nn", "rmse");

  auto reference = make_nn_index("kdtree");
  reference->build(target.points);
  struct Case {
    std::string backend;
    MinimizerKind kind;
    int threads;
  };
  const std::vector<Case> cases{{"kdtree", MinimizerKind::kSvd, 1},       {"kdtree", MinimizerKind::kSvd, 2},
                                {"kdtree", MinimizerKind::kDualQuaternion, 1}, {"nanoflann", MinimizerKind::kSvd, 1},
                                {"nanoflann", MinimizerKind::kSvd, 2},  {"kdtree-climb", MinimizerKind::kSvd, 1}};
  for (const Case& c : cases) {
    std::vector<double> total, build, icp_ms, cpu;
    IcpResult last;
    for (int r = 0; r < runs; ++r) {
      const std::clock_t c0 = std::clock();
      const auto t0 = std::chrono::steady_clock::now();
      // kdtree-climb: the cached kd-tree start (scan the previous iteration's
      // correspondence's leaf, stop there when the ball fits its cell).
      std::unique_ptr<NearestNeighborIndex> index;
      if (c.backend == "kdtree-climb") {
        KdTreeParams kp;
        kp.start_at_hint_leaf = true;
        index = std::make_unique<KdTree>(kp);
      } else {
        index = make_nn_index(c.backend);
      }
      index->build(target.points);
      const auto t1 = std::chrono::steady_clock::now();
      RegistrationTarget tg;
      tg.index = index.get();
      tg.points = target.points;
      IcpParams p;
      p.minimizer = c.kind;
      p.max_dist = 0.25;
      p.max_iterations = iterations;
      p.epsilon = 0.0;  // never converges early: exactly `iterations` iterations
      p.relative_mse = 0.0;
      p.rotation_eps = 0.0;
      p.threads = c.threads;
      last = icp(tg, source.points, T_init, p);
      const auto t2 = std::chrono::steady_clock::now();
      build.push_back(std::chrono::duration<double, std::milli>(t1 - t0).count());
      icp_ms.push_back(std::chrono::duration<double, std::milli>(t2 - t1).count());
      total.push_back(std::chrono::duration<double, std::milli>(t2 - t0).count());
      cpu.push_back(1000.0 * static_cast<double>(std::clock() - c0) / CLOCKS_PER_SEC);
    }
    fmt::print("{:<24} {:>7} {:>10.1f} {:>10.1f} {:>10.1f} {:>10.1f} {:>9.2f}cm {:>7.2f}cm  it={}\n",
               "rescuemap " + c.backend + " " + minimizer_name(c.kind), c.threads, median(total), median(cpu), median(build),
               median(icp_ms), 100.0 * median_nn(*reference, source.points, last.T_target_source), 100.0 * last.rmse,
               last.iterations);
    if (&c == &cases.front()) {
      const Eigen::Matrix4d M = last.T_target_source.matrix();
      fmt::print("  T_target_source row-major: ");
      for (int i = 0; i < 3; ++i)
        for (int k = 0; k < 4; ++k) fmt::print("{:.6f} ", M(i, k));
      fmt::print("\n");
    }
  }
  fmt::print("start (.pose guess): median_nn {:.2f} cm\n", 100.0 * median_nn(*reference, source.points, T_init));
  return 0;
}
