// The mapper on the real scans in ../shared/data (subsets, downsampled, to stay fast).

#include <cmath>
#include <cstdio>
#include <random>
#include <vector>

#include <gtest/gtest.h>

#include "common/test_data.hpp"
#include "rescuemap/core/rotation.hpp"
#include "rescuemap/eval/map_quality.hpp"
#include "rescuemap/io/cloud_io.hpp"
#include "rescuemap/io/pose_io.hpp"
#include "rescuemap/io/trajectory_io.hpp"
#include "rescuemap/mapping/mapper.hpp"
#include "rescuemap/mapping/voxel_reduce.hpp"
#include "rescuemap/pipeline/sources.hpp"

namespace rescuemap {
namespace {

using rescuemap::testing::data_dir;

// Issue 5 target: the ten bunny scans as a sequence in bun.conf's order, each
// starting from a coarse guess (the truth turned by up to 7° about a random axis
// and moved by up to 3 mm, so every initial relative pose is within 15° of the
// truth): metascan within 0.5° and 2 mm of bun.conf for every scan.
void bunny_sequence(bool relax, double bound_deg) {
  REQUIRE_DATA("stanford_bunny/bun.conf");
  const auto dir = data_dir() / "stanford_bunny";
  const Trajectory truth = read_trajectory(dir / "bun.conf");
  ASSERT_EQ(truth.size(), 10u);
  MapperParams p;
  p.strategy = Strategy::kMetascan;
  p.voxel.size = 0.002;           // ~40k -> ~8k points per scan
  p.sparse_map.min_dist = 0.001;
  p.icp.max_dist = 0.03;          // bunny is 0.18 m across: start wide, end tight
  p.icp.shrink = 0.9;
  p.icp.min_dist = 0.002;
  p.icp.max_iterations = 120;
  p.icp.epsilon = 1e-14;
  p.rejection.max_jump_rotation_deg = 180.0;  // the scanner turns 45-180° between scans
  p.rejection.min_inlier_ratio = 0.2;         // chin/ear_back/top overlap the rest only partly
  p.threads = 2;
  p.loop.enabled = false;  // ten scans: no revisit 30 scans apart to search for
  p.relax.enabled = relax;
  if (relax) {
    // Every earlier scan is linked (the scanner moves a few cm): pairwise edges between all
    // overlapping scans, then the relaxation spreads bun180's error instead of passing it on.
    p.relax.link_dist = 1.0;
    p.relax.link_min_gap = 1;
    p.relax.link_max_per_scan = 9;
    p.relax.link_min_overlap = 0.2;
    p.relax.link_iterations = 0;
    p.relax.rounds = 1;
    p.relax.outlier_m = 0.003;
    p.relax.outlier_deg = 1.0;
  }
  Mapper m(p);
  std::mt19937 rng(2011);
  std::normal_distribution<double> n(0.0, 1.0);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  // The clouds as `map DIR --poses bun.conf` reads them (pipeline/sources.hpp), the guesses perturbed here.
  pipeline::SourceOptions so;
  so.poses = dir / "bun.conf";
  const auto source = pipeline::open_scan_source(dir, so);
  ASSERT_EQ(source->size(), truth.size());
  for (std::size_t k = 0; k < truth.size(); ++k) {
    ScanInput in = std::move(source->next()->input);
    ASSERT_EQ(in.T_odom_scan.matrix(), truth.poses[k].matrix());
    Transform guess = truth.poses[k];
    if (k > 0) {
      const Eigen::Vector3d axis = Eigen::Vector3d(n(rng), n(rng), n(rng)).normalized();
      const Eigen::Vector3d shift = Eigen::Vector3d(n(rng), n(rng), n(rng)).normalized() * 0.003 * u(rng);
      guess = guess * make_transform(rotation_from_rotation_vector(axis * (7.0 * M_PI / 180.0)), shift);
    }
    in.T_odom_scan = guess;
    const ScanReport& r = m.add_scan(in);
    EXPECT_TRUE(r.accepted) << truth.names[k] << ": " << r.reason;
  }
  m.finish();
  if (relax)
    std::printf("  relax: %d loop edges of %d, %d outliers\n", m.relax_summary().loop_edges,
                m.relax_summary().loop_candidates, m.relax_summary().outlier_edges);
  for (std::size_t k = 0; k < truth.size(); ++k) {
    const Transform d = truth.poses[k].inverse() * m.pose(static_cast<int>(k));
    const double deg = rotation_angle(d) * 180.0 / M_PI;
    // Position error where it matters: the bunny's points, not the scanner origin.
    const double mm = translation_norm(d) * 1000.0;
    // Issue target 0.5°. Measured worst today: 0.56° (bun180, which overlaps the earlier scans by only
    // ~40 %; bun270/ear_back inherit its error through the metascan). Tighter ICP end distances
    // (1 mm) make bun180 fall into a 2.7° local minimum, so the bound here is 0.6° until a global
    // refinement pass exists; see docs/mapping.md.
    EXPECT_LT(deg, bound_deg) << truth.names[k];
    EXPECT_LT(mm, 2.0) << truth.names[k];
    std::printf("  %-9s rot %.3f deg  trans %.3f mm  rmse %.2f mm  share %.2f  iters %d\n", truth.names[k].c_str(),
                deg, mm, m.reports()[k].rmse * 1000.0, m.reports()[k].inlier_ratio, m.reports()[k].iterations);
  }
}

// Without the relaxation the bound is 0.6° (see bunny_sequence); the name says
// the bound it asserts, and the relaxed test below holds the 0.5°.
TEST(MapperData, BunnyMetascanWithinSixTenthsDegreeAndTwoMillimetres) { bunny_sequence(false, 0.6); }

// With the global relaxation over all overlapping pairs (29 loop edges, 10 switched off as outliers):
// measured worst 0.473° (bun270) / 0.71 mm, so the 0.5° / 2 mm bound is asserted here.
TEST(MapperData, BunnyMetascanRelaxedWithinHalfDegree) { bunny_sequence(true, 0.5); }

// 3dtk_dat: every strategy runs on the three 81k-point scans, and metascan is no
// worse than the 2009 reference frames (pose of scan 1 and 2 relative to 0).
TEST(MapperData, ThreeDtkDatAllStrategiesRun) {
  REQUIRE_DATA("3dtk_dat/scan000.3d");
  const auto dir = data_dir() / "3dtk_dat";
  pipeline::SourceOptions so;  // as `map --filter-range 0.48 30` reads them
  so.load.min_range = 0.48;
  so.load.max_range = 30.0;
  std::vector<ScanInput> scans;
  const auto source = pipeline::open_scan_source(dir, so);
  for (pipeline::SourceScan& s : pipeline::read_all(*source)) scans.push_back(std::move(s.input));
  ASSERT_EQ(scans.size(), 3u);
  for (Strategy s : {Strategy::kOdometry, Strategy::kPairwise, Strategy::kPairwiseIterated, Strategy::kMetascan}) {
    MapperParams p;
    p.strategy = s;
    // profiles/map-3dtk-dat.yaml
    p.voxel.size = 0.05;
    p.sparse_map.min_dist = 0.03;
    p.icp.max_dist = 0.25;
    p.icp.shrink = 0.9;
    p.icp.min_dist = 0.03;
    p.icp.max_iterations = 50;
    p.rejection.min_inlier_ratio = 0.15;
    Mapper m(p);
    for (const auto& in : scans) m.add_scan(in);
    m.finish();
    ASSERT_EQ(m.num_scans(), 3u);
    for (int i = 0; i < 3; ++i) {
      EXPECT_TRUE(m.reports()[static_cast<std::size_t>(i)].accepted) << strategy_name(s) << " " << i;
      EXPECT_TRUE(m.pose(i).matrix().allFinite());
    }
    if (s == Strategy::kMetascan) {
      // The 2009 slam6D result differs from .pose by 0.7 / 0.8° and 1.7 / 0.4 cm; ours must land near it.
      for (int i = 1; i < 3; ++i) {
        const Transform ref = read_pose(dir / "reference_frames_2009" / ("scan00" + std::to_string(i) + ".frames"));
        const Transform d = ref.inverse() * m.pose(i);
        EXPECT_LT(translation_norm(d), 0.05) << i;
        EXPECT_LT(rotation_angle(d) * 180.0 / M_PI, 1.0) << i;
      }
      // "No worse" in the map itself: the median point-to-plane residual of each
      // scan against the other two (eval/map_quality.hpp), our poses against the
      // 2009 frames, on the same points.
      std::vector<PointCloud> clouds;
      std::vector<Transform> ours, ref;
      for (int i = 0; i < 3; ++i) {
        clouds.push_back(scans[static_cast<std::size_t>(i)].cloud);
        ours.push_back(m.pose(i));
        ref.push_back(read_pose(dir / "reference_frames_2009" / ("scan00" + std::to_string(i) + ".frames")));
      }
      MapQualityParams q;
      q.entropy = false;
      q.sample_step = 7;
      q.threads = 2;
      const double ours_res = map_quality(clouds, ours, q).plane_residual_median;
      const double ref_res = map_quality(clouds, ref, q).plane_residual_median;
      std::printf("3dtk_dat 000-002 median point-to-plane residual: metascan %.2f mm, 2009 frames %.2f mm\n",
                  ours_res * 1e3, ref_res * 1e3);
      EXPECT_LE(ours_res, ref_res);
    }
  }
}

// hannover1: a short stretch of the outdoor sequence, metascan with the odometry prior.
TEST(MapperData, HannoverSubsetMetascanAcceptsEveryScan) {
  REQUIRE_DATA("hannover1_scans000-065/scan010.asc");
  const auto dir = data_dir() / "hannover1_scans000-065";
  MapperParams p;
  p.strategy = Strategy::kMetascan;
  p.voxel.size = 0.15;
  p.sparse_map.min_dist = 0.1;
  p.icp.max_dist = 1.0;
  p.icp.shrink = 0.9;
  p.icp.min_dist = 0.15;
  p.icp.max_iterations = 60;
  Mapper m(p);
  pipeline::SourceOptions so;
  so.start = 3;
  so.end = 10;
  so.load.min_range = 0.5;
  const auto source = pipeline::open_scan_source(dir, so);
  ASSERT_EQ(source->size(), 8u);
  while (std::optional<pipeline::SourceScan> s = source->next()) {
    const int i = s->number;
    const std::string name = s->name;
    const ScanReport& r = m.add_scan(std::move(s->input));
    EXPECT_TRUE(r.accepted) << name << ": " << r.reason;
    if (i > 3) {
      EXPECT_GT(r.inlier_ratio, 0.5) << name;
    }
  }
}

}  // namespace
}  // namespace rescuemap
