// Mapping throughput on 81k-point scans (issue 5 target: >= 10 scans/s for
// `metascan` with the sparse point map on the 2-core development machine).
//
// Input: the three real 3dtk_dat scans (81,360 points each before the range
// filter 0.48-30 m), cycled into a sequence of N scans as a robot driving the
// same stretch again and again: scan k is file k mod 3 with its .pose odometry
// disturbed by a seeded error (<= 3 cm, <= 1°), so every scan really has to be
// registered against the growing metascan. Everything the mapper does per scan
// is timed: voxel reduction, ICP against the metascan (incremental index),
// sparse point map insertion and the index update. Reading the files is not.
// Peers in the same run: the same sequence without the sparse map (every
// registered point kept), and pairwise.
//
//   build/mapping/bench/bench_map_throughput [runs=3] [scans=30] [threads=2] [no-incremental]

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <random>
#include <string>
#include <vector>

#include "rescuemap/core/rotation.hpp"
#include "rescuemap/io/cloud_io.hpp"
#include "rescuemap/io/pose_io.hpp"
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

// profiles/map-3dtk-dat.yaml, read as `rescuemap map --profile` reads it; each
// case below changes only the strategy, the sparse map, the index and threads.
MapperParams profile(const app::MapConfig& base, Strategy s, bool sparse, int threads, const std::string& backend) {
  MapperParams p = base.mapper;
  p.strategy = s;
  p.sparse_map.enabled = sparse;
  p.threads = threads;
  p.metascan_backend = backend;
  return p;
}
}  // namespace

int main(int argc, char** argv) {
  const int runs = rescuemap::bench::positional(argc, argv, 1, "runs", 3, 1, 1000);
  const int n_scans = rescuemap::bench::positional(argc, argv, 2, "scans", 30, 2, 100000);
  const int threads = rescuemap::bench::positional(argc, argv, 3, "threads", 2, 1, 256);
  const bool skip_incremental = argc > 4 && std::string(argv[4]) == "no-incremental";
  const std::filesystem::path dir = std::filesystem::path(RESCUEMAP_BENCH_DATA_DIR) / "3dtk_dat";
  if (!std::filesystem::exists(dir / "scan000.3d")) {
    std::printf("no data: %s\n", dir.string().c_str());
    return 0;
  }
  app::MapConfig base;
  app::load_map_profile(std::filesystem::path(RESCUEMAP_PROFILES_DIR) / "map-3dtk-dat.yaml", base);
  ReadOptions ro;
  ro.min_range = base.input.min_range;
  ro.max_range = base.input.max_range;
  std::vector<PointCloud> clouds;
  std::vector<Transform> odo;
  std::size_t raw = 0;
  for (int i = 0; i < 3; ++i) {
    const std::string name = "scan00" + std::to_string(i);
    raw += read_cloud(dir / (name + ".3d")).size();
    clouds.push_back(read_cloud(dir / (name + ".3d"), ro));
    odo.push_back(read_pose(dir / (name + ".pose")));
  }
  std::mt19937 rng(17);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  std::vector<ScanInput> seq;
  for (int k = 0; k < n_scans; ++k) {
    const std::size_t f = static_cast<std::size_t>(k % 3);
    Transform guess = odo[f];
    if (k > 0) {
      const Eigen::Vector3d axis = Eigen::Vector3d(u(rng), u(rng), u(rng)).normalized();
      guess = guess * make_transform(rotation_from_rotation_vector(axis * (u(rng) * M_PI / 180.0)),
                                     Eigen::Vector3d(u(rng), u(rng), u(rng)) * 0.03 / std::sqrt(3.0));
    }
    seq.push_back(ScanInput{clouds[f], guess, static_cast<double>(k)});
  }
  std::printf("3dtk_dat: %zu raw points per scan on average, %zu after the 0.48-30 m filter; %d scans, %d threads\n",
              raw / 3, clouds[0].size(), n_scans, threads);
  struct Case {
    const char* name;
    Strategy strategy;
    bool sparse;
    const char* backend;
  };
  for (const Case& c : {Case{"metascan+sparse kdtree", Strategy::kMetascan, true, "kdtree"},
                        Case{"metascan+sparse incr.", Strategy::kMetascan, true, "incremental"},
                        Case{"metascan dense kdtree", Strategy::kMetascan, false, "kdtree"},
                        Case{"pairwise", Strategy::kPairwise, true, "kdtree"}}) {
    if (c.sparse && !std::string(c.backend).empty() && n_scans > 0 && skip_incremental &&
        std::string(c.backend) == "incremental")
      continue;
    std::vector<double> t;
    std::size_t map_points = 0;
    int rejected = 0;
    double worst_ms = 0.0;
    for (int r = 0; r < runs; ++r) {
      Mapper m(profile(base, c.strategy, c.sparse, threads, c.backend));
      const auto t0 = std::chrono::steady_clock::now();
      for (const ScanInput& in : seq) m.add_scan(in);
      m.finish();
      t.push_back(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
      map_points = m.map_points().size();
      rejected = 0;
      worst_ms = 0.0;
      for (const ScanReport& rep : m.reports()) {
        rejected += rep.accepted ? 0 : 1;
        worst_ms = std::max(worst_ms, rep.time_ms);
      }
    }
    const double s = median(t);
    std::printf("%-24s median %.2f s for %d scans = %.1f scans/s (slowest scan %.0f ms, %d rejected, map %zu points)\n",
                c.name, s, n_scans, n_scans / s, worst_ms, rejected, map_points);
  }
  return 0;
}
