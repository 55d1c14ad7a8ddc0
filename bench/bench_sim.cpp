// Simulating one 3D scan of the default arena (issue 6 target: < 300 ms).
// Runs the ray casting + sensor models (simulate_sweep) and the 3D assembly
// for the first stops of the default run, several repetitions, and prints
// medians per thread count. Usage: bench_sim [repetitions=5] [max_threads=2]

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <vector>

#include "rescuemap/sensor/raw_stop.hpp"
#include "rescuemap/sim/robot_run.hpp"
#include "rescuemap/sim/scan_simulator.hpp"
#include "bench_args.hpp"
#include "bench_stats.hpp"

using namespace rescuemap;

namespace {
using rescuemap::bench::median;
using rescuemap::bench::now_s;
}  // namespace

int main(int argc, char** argv) {
  const int reps = rescuemap::bench::positional(argc, argv, 1, "reps", 5, 1, 1000);
  const int max_threads = rescuemap::bench::positional(argc, argv, 2, "max_threads", 2, 1, 256);
  SimulationParams params;
  const double t_build0 = now_s();
  RobotRun run(params, 1);
  const double t_build = now_s() - t_build0;
  std::printf("arena: %zu triangles, BVH %zu nodes depth %d, built with the run in %.1f ms; %zu stops\n",
              run.arena().mesh.size(), run.arena().bvh.num_nodes(), run.arena().bvh.depth(), 1e3 * t_build,
              run.num_stops());
  std::printf("%-8s %12s %14s %12s %10s %10s\n", "threads", "rays", "points", "simulate_ms", "assemble_ms",
              "Mrays/s");
  for (int threads = 1; threads <= max_threads; ++threads) {
    std::vector<double> t_sim, t_asm;
    std::size_t rays = 0, points = 0;
    for (int r = 0; r < reps; ++r) {
      const std::size_t i = static_cast<std::size_t>(r) % run.num_stops();
      const double t0 = now_s();
      SimulatedSweep sw = simulate_sweep(run.arena(), run.true_pose(i), params.sensor, 0.0, 1, i, threads);
      const double t1 = now_s();
      AssemblyParams ap;
      ap.actuator_latency_s = params.sensor.tilt.latency_s;
      const AssemblyResult a = assemble_scan(sw.scans, sw.geometry, sw.tilt, params.sensor.mount, ap);
      const double t2 = now_s();
      t_sim.push_back(t1 - t0);
      t_asm.push_back(t2 - t1);
      rays = sw.scans.size() * sw.geometry.num_beams;
      points = a.cloud.size();
    }
    const double ms = 1e3 * median(t_sim);
    std::printf("%-8d %12zu %14zu %12.1f %10.1f %10.2f\n", threads, rays, points, ms, 1e3 * median(t_asm),
                static_cast<double>(rays) / ms / 1e3);
  }
  return 0;
}
