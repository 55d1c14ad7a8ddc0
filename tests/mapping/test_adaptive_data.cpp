// The adaptive defaults (adaptive.hpp, docs/mapping.md "Adaptive defaults") on
// real outdoor scans: hannover1 000-065 mapped with MapperParams{} as it is, no
// per-data-set setting, against pairwise registration with the same defaults.

#include <cstdio>
#include <ctime>
#include <string>
#include <utility>
#include <vector>

#include <gtest/gtest.h>

#include "common/test_data.hpp"
#include "rescuemap/eval/revisits.hpp"
#include "rescuemap/io/cloud_io.hpp"
#include "rescuemap/io/pose_io.hpp"
#include "rescuemap/mapping/mapper.hpp"

namespace rescuemap {
namespace {

struct AdaptiveRun {
  std::vector<PointCloud> clouds;
  std::vector<Transform> poses;
  std::vector<ScanReport> reports;
  double cpu_s = 0.0;
};

AdaptiveRun map_hannover_prefix(Strategy strategy, int last) {
  const auto dir = rescuemap::testing::data_dir() / "hannover1_scans000-065";
  MapperParams p;  // the defaults, apart from the strategy under comparison
  p.strategy = strategy;
  AdaptiveRun run;
  std::vector<ScanInput> inputs;
  for (int i = 0; i <= last; ++i) {
    char name[16];
    std::snprintf(name, sizeof name, "scan%03d", i);
    ScanInput in;
    in.cloud = read_cloud(dir / (std::string(name) + ".asc"));
    in.T_odom_scan = read_pose(dir / (std::string(name) + ".pose"));
    in.stamp = i;
    run.clouds.push_back(in.cloud);
    inputs.push_back(std::move(in));
  }
  const std::clock_t c0 = std::clock();
  Mapper m(p);
  for (ScanInput& in : inputs) m.add_scan(std::move(in));
  m.finish();
  run.cpu_s = static_cast<double>(std::clock() - c0) / CLOCKS_PER_SEC;
  run.reports = m.reports();
  for (int i = 0; i <= last; ++i) run.poses.push_back(m.pose(i));
  return run;
}

// Measured (Release, 2-core machine under load; docs/mapping.md "Adaptive defaults"):
// metascan with the defaults 0.1007 m mean median consecutive distance, 0 broken,
// 7.1 s CPU for the 66 scans; pairwise with the same defaults 0.0993 m, the tuned
// profiles/map-hannover1.yaml 0.1027 m. On consecutive pairs pairwise registration
// optimises the measure itself and this stretch has no revisit, so metascan is held to
// pairwise + 5 mm here (measured +1.4 mm) and to the profile's figure; the revisits of
// 000-214 (docs/mapping.md) are where it must be, and is, more consistent than pairwise.
// The time bound has a 3.5x margin.
TEST(AdaptiveData, HannoverPrefixWithDefaultsIsAsConsistentAsPairwiseAndTheProfile) {
  REQUIRE_DATA("hannover1_scans000-065/scan065.asc");
  constexpr int kLast = 65;
  const AdaptiveRun meta = map_hannover_prefix(Strategy::kMetascan, kLast);
  const AdaptiveRun pair = map_hannover_prefix(Strategy::kPairwise, kLast);
  for (const ScanReport& r : meta.reports) EXPECT_TRUE(r.accepted) << r.index << ": " << r.reason;
  // The derived voxel follows the 30 m outdoor scene (KISS-ICP's max_range / 100 scale).
  EXPECT_GT(meta.reports[0].voxel_size, 0.1);
  EXPECT_LT(meta.reports[0].voxel_size, 0.4);
  const std::vector<std::pair<int, int>> cons = consecutive_pairs(meta.clouds.size());
  const RevisitParams rp;
  const ConsistencyResult cm = pair_consistency(meta.clouds, meta.poses, cons, rp);
  const ConsistencyResult cp = pair_consistency(pair.clouds, pair.poses, cons, rp);
  EXPECT_EQ(cm.broken, 0);
  EXPECT_LE(cm.broken, cp.broken);
  EXPECT_LE(cm.mean_median, cp.mean_median + 0.005) << "metascan " << cm.mean_median << " m, pairwise "
                                                    << cp.mean_median;
  EXPECT_LE(cm.mean_median, 0.1027) << "the hannover1 profile's figure";
  EXPECT_LT(meta.cpu_s, 26.0) << "metascan CPU time with the defaults";
}

}  // namespace
}  // namespace rescuemap
