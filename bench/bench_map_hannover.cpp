// hannover1 scans 000-065 (the 3DTK loop; issue 5 target: the whole `metascan`
// run under 6 s on the 2-core development machine). Reads the 66 scans once
// (timed apart), then maps them with each strategy and the parameters of
// profiles/map-hannover1.yaml (read from the file), several runs, and prints the median wall time,
// where it went (voxel reduction / registration / map insertion, summed over
// the scans, from ScanReport), and the pose of scan 064 relative to scan 005
// (odometry: 0.78 m; 3DTK's slam6D with graph relaxation: 9.7 m).
//
//   build/mapping/bench/bench_map_hannover [runs=3] [threads=2] [strategy=all|metascan|...] [metascan_backend=the profile's|incremental|kdtree|nanoflann]

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <string>
#include <vector>

#include "rescuemap/pipeline/sources.hpp"
#include "map_config.hpp"
#include "rescuemap/mapping/mapper.hpp"
#include "bench_args.hpp"
#include "bench_stats.hpp"

#ifndef RESCUEMAP_BENCH_DATA_DIR
#define RESCUEMAP_BENCH_DATA_DIR "../shared/data"
#endif

using namespace rescuemap;

namespace {
using rescuemap::bench::median;
using rescuemap::bench::now_s;

// profiles/map-hannover1.yaml, read as `rescuemap map --profile` reads it.
app::MapConfig hannover_profile() {
  app::MapConfig c;
  app::load_map_profile(std::filesystem::path(RESCUEMAP_PROFILES_DIR) / "map-hannover1.yaml", c);
  return c;
}
}  // namespace

int main(int argc, char** argv) {
  const int runs = rescuemap::bench::positional(argc, argv, 1, "runs", 3, 1, 1000);
  const app::MapConfig profile = hannover_profile();
  const int threads = rescuemap::bench::positional(argc, argv, 2, "threads", profile.mapper.threads, 1, 256);
  const std::string only = argc > 3 ? argv[3] : "all";
  const std::string backend = argc > 4 ? argv[4] : profile.mapper.metascan_backend;
  const std::filesystem::path dir = std::filesystem::path(RESCUEMAP_BENCH_DATA_DIR) / "hannover1_scans000-065";
  if (!std::filesystem::exists(dir / "scan000.asc")) {
    std::printf("no data: %s\n", dir.string().c_str());
    return 0;
  }
  // The scans as `rescuemap map` reads them (pipeline/sources.hpp), with the profile's range filter.
  pipeline::SourceOptions so;
  so.load.min_range = profile.input.min_range;
  so.load.max_range = profile.input.max_range;
  std::vector<ScanInput> seq;
  const double t_read = now_s();
  std::size_t points = 0;
  auto source = pipeline::open_scan_source(dir, so);
  for (pipeline::SourceScan& s : pipeline::read_all(*source)) {
    points += s.input.cloud.size();
    seq.push_back(std::move(s.input));
  }
  std::printf("hannover1 000-065: %zu scans, %zu points, read in %.2f s; %d threads, %d runs (median), metascan "
              "index %s\n", seq.size(), points, now_s() - t_read, threads, runs, backend.c_str());
  std::printf("%-18s %8s %9s %9s %9s %9s %8s %10s\n", "strategy", "wall_s", "reduce_s", "register_s", "merge_s",
              "finish_s", "rejected", "064-005_m");
  for (Strategy s : {Strategy::kOdometry, Strategy::kPairwise, Strategy::kPairwiseIterated, Strategy::kMetascan}) {
    if (only != "all" && only != strategy_name(s)) continue;
    std::vector<double> wall;
    double reduce = 0, reg = 0, merge = 0, fin = 0, rel = 0;
    int rejected = 0;
    for (int r = 0; r < runs; ++r) {
      MapperParams p = profile.mapper;
      p.strategy = s;
      p.threads = threads;
      p.metascan_backend = backend;
      Mapper m(p);
      const double t0 = now_s();
      for (const ScanInput& in : seq) m.add_scan(in);
      const double t1 = now_s();
      m.finish();
      wall.push_back(now_s() - t0);
      fin = now_s() - t1;
      reduce = reg = merge = 0;
      rejected = 0;
      for (const ScanReport& rep : m.reports()) {
        reduce += rep.reduce_ms / 1e3;
        reg += rep.register_ms / 1e3;
        merge += rep.merge_ms / 1e3;
        rejected += rep.accepted ? 0 : 1;
      }
      rel = translation_norm(m.pose(5).inverse() * m.pose(64));
    }
    std::printf("%-18s %8.2f %9.2f %9.2f %9.2f %9.2f %8d %10.2f\n", strategy_name(s).c_str(), median(wall), reduce,
                reg, merge, fin, rejected, rel);
  }
  return 0;
}
