// Sparse point map insertion (SYSTEM.md §6; issue 5 target: a 100k-point scan
// into a 5M-point map in under 100 ms on the 2-core development machine).
//
// Map: 5M points on a floor (z = 0) and two walls, jittered grid at 12 mm
// (d_min = 10 mm, so the map is already sparse). Scan: 100k points, half on
// the mapped floor (these are rejected), half on a new wall (these join).
// Peers in the same run: the same semantics built on the search layer's
// IncrementalIndex (nearest within d_min, then add) and the thesis's way, a
// static kd-tree that must be rebuilt over the whole map for every scan.
//
//   build/release/bench/bench_sparse_map [runs=7] [map_points=5000000] [scan_points=100000]
//
// Every run inserts into a fresh copy of the same map (the copy is not timed), so
// every figure is a first insert into a copied map: cold scratch, and storage
// that must grow. Reported per thread count: median and max wall time of the
// runs, and the median CPU time of the calling thread (the load-independent
// figure at 1 thread on the shared machine; at 2 threads it covers the caller only).
// Last, the refill of a loop closure: every map point moved, into a fresh table or in place.

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <random>
#include <string>
#include <vector>

#include <Eigen/Geometry>

#include "rescuemap/mapping/sparse_point_map.hpp"
#include "rescuemap/search/incremental_index.hpp"
#include "rescuemap/search/kdtree.hpp"
#include "bench_args.hpp"
#include "bench_stats.hpp"

using namespace rescuemap;

namespace {
using rescuemap::bench::median;
using rescuemap::bench::thread_cpu_ms;
double now_ms() {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now().time_since_epoch()).count();
}
}  // namespace

int main(int argc, char** argv) {
  if (argc > 4 || (argc > 1 && (std::string(argv[1]) == "-h" || std::string(argv[1]) == "--help"))) {
    std::fprintf(argc > 4 ? stderr : stdout,
                 "usage: bench_sparse_map [runs=7 (1-1000)] [map_points=5000000 (1000-50000000)] "
                 "[scan_points=100000 (1-10000000)]\n");
    return argc > 4 ? 2 : 0;
  }
  using rescuemap::bench::positional;
  const int runs = positional(argc, argv, 1, "runs", 7, 1, 1000);
  const std::size_t map_n = positional<std::size_t>(argc, argv, 2, "map_points", 5'000'000, 1000, 50'000'000);
  const std::size_t scan_n = positional<std::size_t>(argc, argv, 3, "scan_points", 100'000, 1, 10'000'000);
  std::setvbuf(stdout, nullptr, _IOLBF, 0);
  const float d_min = 0.01f, spacing = 0.012f;
  std::mt19937 rng(1);
  std::uniform_real_distribution<float> jitter(-0.001f, 0.001f);

  std::vector<Point3f> map_pts;
  map_pts.reserve(map_n);
  const auto side = static_cast<std::size_t>(std::sqrt(static_cast<double>(map_n) * 0.6));  // floor: 60 %
  for (std::size_t i = 0; map_pts.size() < map_n * 6 / 10 && i < side; ++i)
    for (std::size_t j = 0; j < side && map_pts.size() < map_n * 6 / 10; ++j)
      map_pts.emplace_back(i * spacing + jitter(rng), j * spacing + jitter(rng), jitter(rng));
  const float extent = side * spacing;
  for (std::size_t k = 0; map_pts.size() < map_n; ++k) {  // walls at x = 0 and y = 0, 3 m high
    const float a = (k / 250) * spacing, h = (k % 250) * spacing;
    if (k % 2 == 0) map_pts.emplace_back(jitter(rng), std::fmod(a, extent), h);
    else map_pts.emplace_back(std::fmod(a, extent), jitter(rng), h);
  }
  std::vector<Point3f> scan(scan_n);
  std::uniform_real_distribution<float> u(0.0f, 1.0f);
  for (std::size_t i = 0; i < scan_n; ++i) {
    if (i % 2 == 0) scan[i] = Point3f(u(rng) * extent * 0.5f, u(rng) * extent * 0.5f, jitter(rng));  // mapped floor
    else scan[i] = Point3f(extent * 0.5f + jitter(rng), u(rng) * 4.0f, u(rng) * 3.0f);              // new wall
  }

  double t0 = now_ms();
  SparsePointMap base(d_min);
  base.append_unchecked(map_pts);
  std::printf("map: %zu points (built in %.0f ms), scan: %zu points, d_min %.0f mm\n", base.size(),
              now_ms() - t0, scan.size(), d_min * 1000.0);

  for (int threads : {1, 2}) {
    std::vector<double> t, cpu;
    std::size_t added = 0;
    for (int r = 0; r < runs; ++r) {
      SparsePointMap m = base;  // copy: every run inserts into the same 5M-point map
      t0 = now_ms();
      const double c0 = thread_cpu_ms();
      added = m.insert(scan, threads).added;
      cpu.push_back(thread_cpu_ms() - c0);
      t.push_back(now_ms() - t0);
    }
    std::printf("sparse_point_map  threads=%d  insert median %.1f ms  max %.1f  min %.1f  (%d runs)  "
                "thread cpu median %.1f ms  added %zu\n",
                threads, median(t), *std::max_element(t.begin(), t.end()), *std::min_element(t.begin(), t.end()),
                runs, median(cpu), added);
  }
  {
    std::vector<double> t;
    std::size_t added = 0;
    for (int r = 0; r < std::min(runs, 3); ++r) {
      IncrementalIndex idx;  // built afresh per run (the build is not timed)
      t0 = now_ms();
      idx.add(map_pts);
      if (r == 0) std::printf("incremental_index build over the map: %.0f ms\n", now_ms() - t0);
      t0 = now_ms();
      std::vector<Point3f> keep;
      for (const Point3f& p : scan) {
        const Neighbor nb = idx.nearest(p, d_min);
        if (!(nb.found() && nb.sq_dist < d_min * d_min)) keep.push_back(p);
      }
      idx.add(keep);
      added = keep.size();
      t.push_back(now_ms() - t0);
    }
    std::printf("incremental_index threads=1  insert median %.1f ms  added %zu\n", median(t), added);
  }
  {
    std::vector<double> t;
    for (int r = 0; r < std::min(runs, 3); ++r) {
      std::vector<Point3f> all = map_pts;
      t0 = now_ms();
      KdTree tree;
      tree.build(all);
      std::vector<Point3f> keep;
      for (const Point3f& p : scan) {
        const Neighbor nb = tree.nearest(p, d_min);
        if (!(nb.found() && nb.sq_dist < d_min * d_min)) keep.push_back(p);
      }
      t.push_back(now_ms() - t0);
    }
    std::printf("static kdtree rebuild + query (thesis-style) median %.1f ms\n", median(t));
  }
  {
    // A loop closure moves every map point with its scan (MapStore::move_points): the
    // same points, turned 1° and shifted 2 cm, refill the table. A fresh table grown by
    // doubling (the way before 2026-12-22) against refilling the one the map holds.
    const Eigen::Matrix3f R = Eigen::AngleAxisf(0.0175f, Eigen::Vector3f::UnitZ()).toRotationMatrix();
    std::vector<Point3f> moved;
    moved.reserve(base.size());
    for (const Point3f& p : base.points()) moved.push_back(R * p + Point3f(0.02f, 0.0f, 0.0f));
    std::vector<double> fresh, refill;
    for (int r = 0; r < runs; ++r) {
      SparsePointMap m = base;  // the copy is not timed
      t0 = now_ms();
      SparsePointMap f(d_min);
      f.append_unchecked(moved);
      fresh.push_back(now_ms() - t0);
      t0 = now_ms();
      m.replace_unchecked(moved);
      refill.push_back(now_ms() - t0);
    }
    std::printf("move the map (%zu points): fresh table median %.1f ms, replace_unchecked median %.1f ms (%.2fx)\n",
                moved.size(), median(fresh), median(refill), median(fresh) / median(refill));
  }
  return 0;
}
