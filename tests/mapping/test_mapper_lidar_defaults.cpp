// The mapper's default minimiser (GICP, MapperParams::icp) on a simulated spinning-LiDAR
// run, against point-to-point: the reason the default is GICP (docs/mapping.md,
// "Adaptive defaults"). Point-to-point is biased by the rings' sampling of the floor and
// walls; GICP models each point's surface. Measured with `bench_lidar_run 3 1 0 2
// svd,gicp` on the 25-stop run: 0.33 cm (GICP) against 1.45 cm (point-to-point), medians
// of seeds 1-3. Here the first 12 stops of seed 1, to bound the time (4.5 s in Release).

#include <gtest/gtest.h>

#include <cstdio>
#include <vector>

#include "rescuemap/eval/trajectory_error.hpp"
#include "rescuemap/mapping/mapper.hpp"
#include "rescuemap/sim/lidar_simulator.hpp"
#include "rescuemap/sim/robot_run.hpp"

namespace rescuemap {
namespace {

struct LidarRun {
  std::vector<ScanInput> inputs;
  std::vector<Transform> truth;  // T_world_lidar
};

LidarRun simulate_lidar_run(std::size_t stops) {
  SimulationParams sim;
  sim.threads = 2;
  const RobotRun run(sim, 1);
  const SpinningLidarParams lidar;  // 32 rings, 2 cm noise, invalid returns kept at (0, 0, 0)
  const Transform T_robot_lidar = make_transform(Eigen::Matrix3d::Identity(), Eigen::Vector3d(0.0, 0.0, 0.6));
  LidarRun r;
  for (std::size_t i = 0; i < stops && i < run.num_stops(); ++i) {
    const SimulatedStop st = run.stop(i);
    ScanInput in;
    in.cloud = simulate_lidar_turn(run.arena(), st.T_world_robot_true * T_robot_lidar, lidar, 1, i, 2);
    in.T_odom_scan = st.T_odom_robot * T_robot_lidar;  // the noisy odometry + IMU guess
    in.stamp = st.stamp;
    r.inputs.push_back(std::move(in));
    r.truth.push_back(st.T_world_robot_true * T_robot_lidar);
  }
  return r;
}

double ate_m(const LidarRun& run, const MapperParams& p) {
  Mapper mapper(p);
  for (const ScanInput& s : run.inputs) mapper.add_scan(s);
  mapper.finish();
  std::vector<Transform> est;
  for (std::size_t i = 0; i < run.inputs.size(); ++i) {
    EXPECT_TRUE(mapper.reports()[i].accepted) << "scan " << i << ": " << mapper.reports()[i].reason;
    est.push_back(mapper.pose(static_cast<int>(i)));
  }
  TrajectoryErrorParams ep;
  ep.alignment = Alignment::kSe3;
  return trajectory_error(est, run.truth, associate_by_index(est.size(), run.truth.size()), ep).ate_trans.rmse;
}

TEST(MapperLidarDefaults, DefaultGicpBeatsPointToPointOnASpinningLidarRun) {
  const LidarRun run = simulate_lidar_run(12);
  ASSERT_EQ(run.inputs.size(), 12u);
  MapperParams defaults;
  defaults.threads = 2;
  ASSERT_EQ(defaults.icp.minimizer, MinimizerKind::kGicp);
  MapperParams svd = defaults;
  svd.icp.minimizer = MinimizerKind::kSvd;
  const double gicp_ate = ate_m(run, defaults), svd_ate = ate_m(run, svd);
  std::printf("12 LiDAR stops, seed 1: ATE default (GICP) %.2f cm, point-to-point %.2f cm\n", 100 * gicp_ate,
              100 * svd_ate);
  // Measured 0.12 cm against 0.32 cm (Release, GCC).
  EXPECT_LT(gicp_ate, 0.005);
  EXPECT_LT(1.5 * gicp_ate, svd_ate);
}

}  // namespace
}  // namespace rescuemap
