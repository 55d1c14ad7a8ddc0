// The mapper on a simulated run of three laps round the arena (issue 12): online
// loop closing has to pull a drifting chain back onto the revisited places.
// Release only in CI (about 40 s on the 2-core machine; left out under the
// sanitizers, scripts/test.sh).

#include <cstdio>
#include <vector>

#include <gtest/gtest.h>

#include "rescuemap/eval/trajectory_error.hpp"
#include "rescuemap/mapping/mapper.hpp"
#include "rescuemap/sim/robot_run.hpp"

namespace rescuemap {
namespace {

struct LapsMapResult {
  double ate_m = 0.0;
  int closures = 0;
};

// The demo's former mapper settings, pairwise, point-to-point: a chain that drifts, which
// this test needs (with the mapper's default GICP the chain alone ends at 4.7 cm here).
LapsMapResult map_sim_laps(const std::vector<SimulatedStop>& stops, bool loop) {
  MapperParams mp;
  mp.strategy = Strategy::kPairwise;
  mp.icp.minimizer = MinimizerKind::kSvd;
  mp.voxel.size = 0.05;
  mp.icp.max_dist = 0.25;
  mp.icp.shrink = 0.93;
  mp.icp.min_dist = 0.05;
  mp.icp.max_iterations = 150;
  mp.icp.threads = 2;
  mp.rejection.max_jump_rotation_deg = 120.0;  // the corners: up to ~90° between stops
  mp.sparse_map.min_dist = 0.03;
  mp.threads = 2;
  mp.loop.enabled = loop;
  Mapper mapper(mp);
  std::vector<Transform> truth, est;
  for (const SimulatedStop& s : stops) {
    mapper.add_scan(ScanInput{s.cloud, s.T_odom_robot, s.stamp});
    truth.push_back(s.T_world_robot_true);
  }
  mapper.finish();
  for (std::size_t i = 0; i < stops.size(); ++i) est.push_back(mapper.pose(static_cast<int>(i)));
  TrajectoryErrorParams ep;
  ep.alignment = Alignment::kSe3;
  LapsMapResult r;
  r.ate_m = trajectory_error(est, truth, associate_by_index(est.size(), truth.size()), ep).ate_trans.rmse;
  r.closures = mapper.loop_closures();
  return r;
}

// Three laps (69 stops) with a coarser scanner (1° steps at 10 Hz, ~20k beams per
// stop; profiles/sim-laps.yaml) to bound the time. Measured with
// `bench_sim_laps 3 3 1 2 pairwise coarse` (docs/mapping.md, "Simulated multi-lap
// run"): ATE without closing 18.1 / 19.7 cm for seeds 1-2, with closing 2.85 / 3.60 cm,
// 7 / 11 closures (seed 3 not measured yet).
TEST(MapperSimLaps, LoopClosingPullsThreeLapsOfDriftBackOntoTheRevisits) {
  SimulationParams sim;
  sim.sensor.scanner.step_deg = 1.0;
  sim.sensor.scanner.scan_rate_hz = 10.0;
  sim.path.laps = 3;
  sim.threads = 2;
  const RobotRun run(sim, 1);
  ASSERT_EQ(run.num_stops(), 69u);
  std::vector<SimulatedStop> stops;
  for (std::size_t i = 0; i < run.num_stops(); ++i) stops.push_back(run.stop(i));
  const LapsMapResult off = map_sim_laps(stops, false);
  const LapsMapResult on = map_sim_laps(stops, true);
  std::printf("3 laps, seed 1: ATE pairwise %.2f cm, with loop closing %.2f cm (%d closures)\n", 100 * off.ate_m,
              100 * on.ate_m, on.closures);
  EXPECT_EQ(off.closures, 0);
  EXPECT_GT(off.ate_m, 0.10);  // the chain alone drifts
  EXPECT_GE(on.closures, 2);        // the loop closes on lap 2 and again on lap 3
  EXPECT_LT(on.ate_m, 0.04);
}

}  // namespace
}  // namespace rescuemap
