// Measures each kd-tree idea of issue 3 on its own (A/B against our default and
// nanoflann in the same run, interleaved): the cached kd-tree start, chained
// hints, Morton order, split rules, leaf sizes; nanoflann's leaf size. 3dtk_dat scan001
// moved by its pose against scan000 (0.48-30 m), exact 1-NN within 100 mm,
// 1 thread. Times are the thread's CPU time (robust on the shared, loaded
// machine) and wall time, medians over the runs.
//
// Run: build/<dir>/bench/bench_nns_ideas [../shared/data] [runs=9]

#include <time.h>

#include <algorithm>
#include <chrono>
#include <filesystem>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include <fmt/core.h>

#include "rescuemap/core/transform.hpp"
#include "rescuemap/io/cloud_io.hpp"
#include "rescuemap/io/pose_io.hpp"
#include "rescuemap/search/backends/nanoflann_index.hpp"
#include "rescuemap/search/kdtree.hpp"
#include "bench_args.hpp"
#include "bench_stats.hpp"

using namespace rescuemap;

namespace {
using rescuemap::bench::median;
using rescuemap::bench::thread_cpu_ms;
double wall_ms() {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now().time_since_epoch()).count();
}
double minimum(const std::vector<double>& v) { return v.empty() ? 0 : *std::min_element(v.begin(), v.end()); }
struct Variant {
  std::string name;
  std::function<std::unique_ptr<NearestNeighborIndex>()> make;
  std::vector<double> build_cpu, query_cpu, query_wall;
  std::size_t found = 0;
};
}  // namespace

int main(int argc, char** argv) {
  const std::filesystem::path data = argc > 1 ? argv[1] : "../shared/data";
  const int runs = rescuemap::bench::positional(argc, argv, 2, "runs", 9, 1, 1000);
  const auto dir = data / "3dtk_dat";
  ReadOptions ro;
  ro.min_range = 0.48;
  ro.max_range = 30.0;
  const PointCloud model = read_cloud(dir / "scan000.3d", ro);
  PointCloud qc = read_cloud(dir / "scan001.3d", ro);
  transform_in_place(read_pose(dir / "scan001.pose"), qc.points);
  // As bench-nns: 81,360 queries (the file repeated from the start).
  std::vector<Point3f> queries(81360);
  for (std::size_t i = 0; i < queries.size(); ++i) queries[i] = qc.points[i % qc.size()];
  const float max_dist = 0.1F;

  auto kd = [](KdTreeParams p) { return [p] { return std::make_unique<KdTree>(p); }; };
  auto nano = [](int leaf) {
    return [leaf] {
      NanoflannParams p;
      p.leaf_size = leaf;
      return std::make_unique<NanoflannIndex>(p);
    };
  };
  std::vector<Variant> variants;
  variants.push_back({"kdtree default", kd(KdTreeParams{}), {}, {}, {}, 0});
  {
    KdTreeParams p;
    p.start_at_hint_leaf = true;
    variants.push_back({"kdtree, cached-tree climb from the hint leaf", kd(p), {}, {}, {}, 0});
  }
  {
    KdTreeParams p;
    p.chain_hints = false;
    variants.push_back({"kdtree, no chained hints", kd(p), {}, {}, {}, 0});
  }
  {
    KdTreeParams p;
    p.sort_queries = true;
    variants.push_back({"kdtree, Morton query order", kd(p), {}, {}, {}, 0});
  }
  for (const int below : {0, 1 << 24}) {
    KdTreeParams p;
    p.median_below_leaves = below;
    const char* name =
        below == 0 ? "kdtree, midpoint splits everywhere" : "kdtree, median splits everywhere (old rule)";
    variants.push_back({name, kd(p), {}, {}, {}, 0});
  }
  for (const int leaf : {4, 6, 12, 16, 24, 32, 48, 64, 128}) {
    KdTreeParams p;
    p.leaf_size = leaf;
    variants.push_back({fmt::format("kdtree, leaf {}", leaf), kd(p), {}, {}, {}, 0});
  }
  for (const int leaf : {5, 10, 20}) variants.push_back({fmt::format("nanoflann, leaf {}", leaf), nano(leaf), {}, {}, {}, 0});

  std::vector<Neighbor> out(queries.size());
  for (int r = 0; r < runs; ++r)
    for (Variant& v : variants) {
      auto index = v.make();
      double c0 = thread_cpu_ms();
      index->build(model.points);
      v.build_cpu.push_back(thread_cpu_ms() - c0);
      c0 = thread_cpu_ms();
      const double w0 = wall_ms();
      index->nearest_batch(queries, max_dist, out, 1);
      v.query_wall.push_back(wall_ms() - w0);
      v.query_cpu.push_back(thread_cpu_ms() - c0);
      v.found = static_cast<std::size_t>(std::count_if(out.begin(), out.end(), [](const Neighbor& n) { return n.found(); }));
    }
  fmt::print("model {} points, {} queries, 100 mm, 1 thread, median of {} runs (CPU = thread CPU time)\n",
             model.size(), queries.size(), runs);
  fmt::print("(min = the least disturbed run, the better estimate on a loaded machine)\n");
  fmt::print("{:<44} {:>12} {:>12} {:>12} {:>12} {:>13} {:>8}\n", "variant", "build CPU", "build min", "query CPU",
             "query min", "query wall", "found");
  for (const Variant& v : variants)
    fmt::print("{:<44} {:>12.2f} {:>12.2f} {:>12.2f} {:>12.2f} {:>13.2f} {:>8}\n", v.name, median(v.build_cpu),
               minimum(v.build_cpu), median(v.query_cpu), minimum(v.query_cpu), median(v.query_wall), v.found);
  return 0;
}
