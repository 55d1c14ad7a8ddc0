// The incremental index against rebuilding the static kd-tree, on a map grown
// from real scans (issue 3 targets: adding a 100k-point scan to a 2M-point map
// in under 50 ms; exact 1-NN within 1.5x of the static kdtree).
//
// The 2M-point map is 3dtk_dat scans 000-002 (in the frame of scan000 via their
// poses) visited again and again: each visit is the three scans under a random
// small pose error (±0.3 m, ±3°), as a robot re-scanning the same rooms. The
// added "scan" is 100k points from a further visit. Queries: scan001 moved by
// its pose (81k points), 100 mm maximum distance, 1 thread.
//
// Run: build/<dir>/bench/bench_incremental_index [../shared/data] [runs=5] [cell_size=0.2] [leaf_size=32]

#include <time.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <random>
#include <string>
#include <vector>

#include <fmt/core.h>

#include "rescuemap/core/transform.hpp"
#include "rescuemap/io/cloud_io.hpp"
#include "rescuemap/io/pose_io.hpp"
#include "rescuemap/search/incremental_index.hpp"
#include "rescuemap/search/kdtree.hpp"
#include "bench_stats.hpp"

using namespace rescuemap;
using Clock = std::chrono::steady_clock;

namespace {
using rescuemap::bench::median;
using rescuemap::bench::thread_cpu_ms;
double ms_since(Clock::time_point t0) { return std::chrono::duration<double, std::milli>(Clock::now() - t0).count(); }
// Thread CPU time: on the shared, loaded machine wall time mostly measures the other jobs.
Transform random_error(std::mt19937& rng) {
  std::uniform_real_distribution<double> t(-0.3, 0.3), a(-3.0 * M_PI / 180, 3.0 * M_PI / 180);
  Transform T = Transform::Identity();
  T.rotate(Eigen::AngleAxisd(a(rng), Eigen::Vector3d::UnitZ()) * Eigen::AngleAxisd(a(rng), Eigen::Vector3d::UnitY()) *
           Eigen::AngleAxisd(a(rng), Eigen::Vector3d::UnitX()));
  T.pretranslate(Eigen::Vector3d(t(rng), t(rng), t(rng)));
  return T;
}
}  // namespace

int main(int argc, char** argv) {
  const std::filesystem::path data = argc > 1 ? argv[1] : "../shared/data";
  const int runs = argc > 2 ? std::max(1, std::atoi(argv[2])) : 5;
  IncrementalIndexParams ip;  // optional: cell size (m) and leaf size, for the sweep
  if (argc > 3) ip.cell_size = std::atof(argv[3]);
  if (argc > 4) ip.leaf_size = std::atoi(argv[4]);
  const auto dir = data / "3dtk_dat";
  ReadOptions ro;
  ro.min_range = 0.48;
  ro.max_range = 30.0;
  std::vector<std::vector<Point3f>> scans;
  const Transform T0inv = read_pose(dir / "scan000.pose").inverse();
  for (int i = 0; i < 3; ++i) {
    const std::string stem = fmt::format("scan{:03d}", i);
    PointCloud c = read_cloud(dir / (stem + ".3d"), ro);
    transform_in_place(T0inv * read_pose(dir / (stem + ".pose")), c.points);
    scans.push_back(std::move(c.points));
  }
  std::mt19937 rng(42);
  auto visit = [&] {
    std::vector<Point3f> v;
    const Transform E = random_error(rng);
    for (const auto& s : scans) {
      std::vector<Point3f> p = s;
      transform_in_place(E, p);
      v.insert(v.end(), p.begin(), p.end());
    }
    return v;
  };
  std::vector<Point3f> map;
  while (map.size() < 2000000) {
    auto v = visit();
    map.insert(map.end(), v.begin(), v.end());
  }
  map.resize(2000000);
  std::vector<std::vector<Point3f>> additions;
  for (int r = 0; r < runs; ++r) {
    auto v = visit();
    v.resize(100000);
    additions.push_back(std::move(v));
  }
  const std::vector<Point3f>& queries = scans[1];
  const float max_dist = 0.1F;
  fmt::print("map {} points, additions of {} points, {} queries, {} runs\n", map.size(), additions[0].size(),
             queries.size(), runs);

  IncrementalIndex inc(ip);
  auto t = Clock::now();
  inc.add(map);
  const double initial_ms = ms_since(t);
  std::vector<double> add_ms, add_cpu;
  for (const auto& a : additions) {
    t = Clock::now();
    const double c0 = thread_cpu_ms();
    inc.add(a);
    add_cpu.push_back(thread_cpu_ms() - c0);
    add_ms.push_back(ms_since(t));
  }
  std::vector<Point3f> all = map;
  for (const auto& a : additions) all.insert(all.end(), a.begin(), a.end());
  KdTree tree;
  std::vector<double> rebuild_ms;
  for (int r = 0; r < runs; ++r) {
    t = Clock::now();
    tree.build(all);
    rebuild_ms.push_back(ms_since(t));
  }
  std::vector<Neighbor> a(queries.size()), b(queries.size());
  std::vector<double> q_inc, q_tree, c_inc, c_tree;
  // Queries are cheap next to the rebuilds: 3 x runs query passes, the two
  // indices interleaved, so both see the same machine load.
  for (int r = 0; r < 3 * runs; ++r) {
    t = Clock::now();
    double c0 = thread_cpu_ms();
    inc.nearest_batch(queries, max_dist, a, 1);
    c_inc.push_back(thread_cpu_ms() - c0);
    q_inc.push_back(ms_since(t));
    t = Clock::now();
    c0 = thread_cpu_ms();
    tree.nearest_batch(queries, max_dist, b, 1);
    c_tree.push_back(thread_cpu_ms() - c0);
    q_tree.push_back(ms_since(t));
  }
  std::size_t mismatches = 0;
  for (std::size_t i = 0; i < queries.size(); ++i)
    mismatches += (a[i].found() != b[i].found() || (a[i].found() && a[i].sq_dist != b[i].sq_dist)) ? 1 : 0;
  fmt::print("incremental: first add of the 2M map {:.1f} ms; add 100k to the map: median {:.2f} ms wall (max {:.2f}), "
             "{:.2f} ms CPU (max {:.2f})\n",
             initial_ms, median(add_ms), *std::max_element(add_ms.begin(), add_ms.end()), median(add_cpu),
             *std::max_element(add_cpu.begin(), add_cpu.end()));
  fmt::print("kdtree: rebuild over {} points: median {:.1f} ms\n", all.size(), median(rebuild_ms));
  fmt::print("1-NN 100 mm, {} queries, 1 thread, median of {} passes: incremental {:.2f} ms, kdtree {:.2f} ms, ratio {:.2f} (wall); CPU "
             "{:.2f} vs {:.2f} ms, ratio {:.2f}\n",
             queries.size(), q_inc.size(), median(q_inc), median(q_tree), median(q_inc) / median(q_tree), median(c_inc),
             median(c_tree), median(c_inc) / median(c_tree));
  std::string each;
  for (const double c : add_cpu) each += fmt::format(" {:.1f}", c);
  fmt::print("incremental: each add (ms CPU):{}\n", each);
  fmt::print("incremental: cell {} m, leaf size {}, {} cells, at most {} points in one, {} leaves, depth {}; results "
             "differing from kdtree: {}\n",
             ip.cell_size, ip.leaf_size, inc.cell_count(), inc.max_cell_points(), inc.leaf_count(), inc.depth(),
             mismatches);
  return mismatches == 0 ? 0 : 1;
}
