// The mapper with its default settings on simulated runs of a spinning LiDAR (issue 13
// item 5, issue 12's "defaults that carry"): the robot drives the simulator's default
// run, stops, and takes one turn of a 32-ring LiDAR (SpinningLidarParams: 0.2° azimuth
// step, 2 cm range noise, invalid returns at (0, 0, 0) kept) from 0.6 m above its base;
// the noisy odometry + IMU guess is the simulator's. The same run with the nodding
// scanner, mapped with the same defaults, is the reference row. Errors against the
// simulator's ground truth: ATE (SE(3)-aligned RMSE of the positions), rotation ATE,
// RPE between consecutive stops.
//
//   bench_lidar_run [seeds=3] [first_seed=1] [scene=0 arena | 1 outdoor] [threads=2]
//                   [minimizers=svd,gicp] [drop_invalid=0]
//   BENCH_MAP_YAML="{icp: {kernel: huber}}" applies map-profile keys over the defaults of every
//   row (the same mechanism as bench_sim_laps and bench_terrain; a row's minimiser still wins).
//   BENCH_TRUE_ODOM=1 gives the LiDAR rows the true poses as their odometry: what is left
//   is the registration's own bias, not its basin.
//   BENCH_LIDAR_SCANS=1 lists every scan's registration and its final error against the truth
//   (both relative to the first scan; tilt: the angle between the true and the estimated z),
//   and the odometry's error per step with the true tilt of the stop.
//
// "outdoor" is the arena's layout scaled x4 (24 x 17 m, 4 m walls; bench_lidar_registration's
// yard) with stops every 4 m. The robot keeps its size there, so a stop with a wheel on a
// stepfield block stands steeply tilted (stop 2 of seeds 1-3: 52°; docs/mapping.md). Prints one row per seed and sensor/minimiser, then the medians.

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <cstdio>
#include <sstream>
#include <string>
#include <vector>

#include "bench_args.hpp"
#include "map_config.hpp"
#include "sim_scenes.hpp"
#include "bench_stats.hpp"
#include "rescuemap/core/rotation.hpp"
#include "rescuemap/eval/trajectory_error.hpp"
#include "rescuemap/mapping/mapper.hpp"
#include "rescuemap/sim/lidar_simulator.hpp"
#include "rescuemap/sim/robot_run.hpp"

using namespace rescuemap;

namespace {

struct RunErrors {
  double ate = 0.0, rot_deg = 0.0, rpe = 0.0, ms_per_scan = 0.0;
  int rejected = 0;
  double reduced = 0.0, iterations = 0.0, register_ms = 0.0, max_dist = 0.0;  // medians over the scans
};

RunErrors lidar_run_errors(const std::vector<Transform>& est, const std::vector<Transform>& truth) {
  TrajectoryErrorParams ep;
  ep.alignment = Alignment::kSe3;
  const TrajectoryErrorResult e = trajectory_error(est, truth, associate_by_index(est.size(), truth.size()), ep);
  RunErrors r;
  r.ate = e.ate_trans.rmse;
  r.rot_deg = e.ate_rot.rmse;
  r.rpe = e.rpe_trans.rmse;
  return r;
}

struct Scans {
  std::vector<ScanInput> inputs;
  std::vector<Transform> truth;  // T_world_scan
};

// The error of the estimated motion est_a -> est_b against the true ref_a -> ref_b: position
// (cm), rotation (degrees) and tilt (degrees between the true and the estimated z axis).
struct MotionError {
  double cm = 0.0, deg = 0.0, tilt_deg = 0.0;
};
double tilt_deg(const Eigen::Matrix3d& R) { return std::acos(std::clamp(R(2, 2), -1.0, 1.0)) * 180.0 / M_PI; }
MotionError motion_error(const Transform& ref_a, const Transform& ref_b, const Transform& est_a, const Transform& est_b) {
  const Transform E = (ref_a.inverse() * ref_b).inverse() * (est_a.inverse() * est_b);
  return {100.0 * E.translation().norm(), Eigen::AngleAxisd(E.rotation()).angle() * 180.0 / M_PI,
          tilt_deg(E.rotation())};
}

RunErrors map_run(const Scans& scans, const MapperParams& mp) {
  const auto t0 = std::chrono::steady_clock::now();
  Mapper mapper(mp);
  for (const ScanInput& s : scans.inputs) mapper.add_scan(s);
  mapper.finish();
  const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  std::vector<Transform> est;
  for (std::size_t i = 0; i < scans.inputs.size(); ++i) est.push_back(mapper.pose(static_cast<int>(i)));
  RunErrors r = lidar_run_errors(est, scans.truth);
  r.ms_per_scan = 1e3 * s / static_cast<double>(scans.inputs.size());
  std::vector<double> red, it, reg, md;
  for (const ScanReport& rep : mapper.reports()) {
    r.rejected += rep.accepted ? 0 : 1;
    // The scan's final pose against the truth, both relative to the first scan.
    const auto i = static_cast<std::size_t>(rep.index);
    const MotionError e = motion_error(scans.truth[0], scans.truth[i], est[0], est[i]);
    red.push_back(static_cast<double>(rep.reduced_points));
    it.push_back(rep.iterations);
    reg.push_back(rep.register_ms);
    if (rep.index > 0) md.push_back(rep.max_dist);
    if (std::getenv("BENCH_LIDAR_SCANS"))
      std::printf("  scan %2d %s iter %3d inliers %.2f rmse %.3f max_dist %.2f voxel %.3f err %6.1f cm %5.2f deg "
                  "(tilt %5.2f) %s %s\n", rep.index, rep.accepted ? "ok " : "REJ", rep.iterations, rep.inlier_ratio,
                  rep.rmse, rep.max_dist, rep.voxel_size, e.cm, e.deg, e.tilt_deg, rep.start.c_str(),
                  rep.reason.c_str());
  }
  r.max_dist = md.empty() ? 0.0 : bench::median(md);
  r.reduced = bench::median(red);
  r.iterations = bench::median(it);
  r.register_ms = bench::median(reg);
  return r;
}

// The defaults with BENCH_MAP_YAML's profile keys applied through the CLI's map-profile schema.
MapperParams bench_mapper(int threads) {
  app::MapConfig c;
  if (const char* extra = std::getenv("BENCH_MAP_YAML")) app::apply_map_yaml_text(extra, c, "BENCH_MAP_YAML");
  c.mapper.threads = threads;
  c.mapper.validate();
  return c.mapper;
}

std::vector<std::string> split_names(const std::string& list) {
  std::vector<std::string> out;
  std::stringstream ss(list);
  for (std::string item; std::getline(ss, item, ',');)
    if (!item.empty()) out.push_back(item);
  return out;
}

int run(int argc, char** argv) {
  const int seeds = bench::positional<int>(argc, argv, 1, "seeds", 3, 1, 1000);
  const auto first_seed = bench::positional<std::uint64_t>(argc, argv, 2, "first_seed", 1, 0, UINT64_MAX / 2);
  const int scene = bench::positional<int>(argc, argv, 3, "scene", 0, 0, 1);
  const int threads = bench::positional<int>(argc, argv, 4, "threads", 2, 1, 256);
  const std::vector<std::string> minimizers = split_names(argc > 5 ? argv[5] : "svd,gicp");
  const int drop_invalid = bench::positional<int>(argc, argv, 6, "drop_invalid", 0, 0, 1);
  for (const std::string& m : minimizers) (void)minimizer_from_name(m);  // refuses an unknown name

  SimulationParams sim;
  if (scene == 1) {
    sim.arena = bench::outdoor_yard();
    sim.path.stop_spacing_m = 4.0;
  }
  sim.threads = threads;
  sim.validate();
  SpinningLidarParams lidar;
  lidar.keep_invalid = drop_invalid == 0;
  lidar.validate();
  const Transform T_robot_lidar = make_transform(Eigen::Matrix3d::Identity(), Eigen::Vector3d(0.0, 0.0, 0.6));

  std::vector<std::string> rows;
  std::vector<std::vector<double>> ate, rot, rpe, ms;
  auto record = [&](std::size_t k, const std::string& name, std::uint64_t seed, const RunErrors& e, std::size_t n) {
    if (ate.size() <= k) {
      rows.push_back(name);
      ate.emplace_back();
      rot.emplace_back();
      rpe.emplace_back();
      ms.emplace_back();
    }
    ate[k].push_back(e.ate);
    rot[k].push_back(e.rot_deg);
    rpe[k].push_back(e.rpe);
    ms[k].push_back(e.ms_per_scan);
    std::printf("seed %2llu  %-14s %3zu scans  ATE %6.2f cm  rot %6.3f deg  RPE %6.2f cm  %7.1f ms/scan  %d rejected"
                "  (median: %.0f points after reduction, %.0f iterations, %.0f ms registering, max_dist %.2f m)\n",
                static_cast<unsigned long long>(seed), name.c_str(), n, 100.0 * e.ate, e.rot_deg, 100.0 * e.rpe,
                e.ms_per_scan, e.rejected, e.reduced, e.iterations, e.register_ms, e.max_dist);
    std::fflush(stdout);
  };
  std::printf("%s, default run (%s), mapper defaults (metascan), %d threads; LiDAR: %d rings, %.1f deg azimuth step, "
              "%.0f cm noise, invalid returns %s\n",
              scene == 1 ? "outdoor yard" : "arena", scene == 1 ? "stops every 4 m" : "default stops", threads,
              lidar.rings, lidar.azimuth_step_deg, 100.0 * lidar.range_noise_sigma,
              lidar.keep_invalid ? "kept at (0, 0, 0)" : "dropped");
  for (int s = 0; s < seeds; ++s) {
    const std::uint64_t seed = first_seed + static_cast<std::uint64_t>(s);
    const RobotRun run(sim, seed);
    Scans nodding, spinning, odometry;
    std::size_t points = 0;
    for (std::size_t i = 0; i < run.num_stops(); ++i) {
      SimulatedStop st = run.stop(i);
      nodding.truth.push_back(st.T_world_robot_true);
      odometry.truth.push_back(st.T_world_robot_true * T_robot_lidar);
      spinning.truth.push_back(st.T_world_robot_true * T_robot_lidar);
      odometry.inputs.push_back(ScanInput{PointCloud{}, st.T_odom_robot * T_robot_lidar, st.stamp});
      ScanInput l;
      l.cloud = simulate_lidar_turn(run.arena(), st.T_world_robot_true * T_robot_lidar, lidar, seed, i, threads);
      // The sensor frame: ranges are |p|.
      l.T_odom_scan = (std::getenv("BENCH_TRUE_ODOM") ? st.T_world_robot_true : st.T_odom_robot) * T_robot_lidar;
      l.stamp = st.stamp;
      points += l.cloud.size();
      spinning.inputs.push_back(std::move(l));
      nodding.inputs.push_back(ScanInput{std::move(st.cloud), st.T_odom_robot, st.stamp});
    }
    std::vector<Transform> odo;
    for (const ScanInput& in : odometry.inputs) odo.push_back(in.T_odom_scan);
    record(0, "odometry", seed, lidar_run_errors(odo, odometry.truth), odo.size());
    if (std::getenv("BENCH_LIDAR_SCANS"))  // the odometry's error per step: what each registration starts from
      for (std::size_t i = 1; i < odo.size(); ++i) {
        const MotionError e = motion_error(odometry.truth[i - 1], odometry.truth[i], odo[i - 1], odo[i]);
        std::printf("  step %2zu odometry error %5.1f cm %5.2f deg (tilt %5.2f); true tilt %5.2f deg\n", i, e.cm,
                    e.deg, e.tilt_deg, tilt_deg(odometry.truth[i].rotation()));
      }
    const MapperParams mp = bench_mapper(threads);
    record(1, "nodding, default", seed, map_run(nodding, mp), nodding.inputs.size());
    std::size_t k = 2;
    for (const std::string& m : minimizers) {
      MapperParams lp = bench_mapper(threads);
      lp.icp.minimizer = minimizer_from_name(m);
      record(k++, "lidar, " + m, seed, map_run(spinning, lp), spinning.inputs.size());
    }
    std::printf("seed %2llu  %.0f LiDAR points per turn\n", static_cast<unsigned long long>(seed),
                static_cast<double>(points) / static_cast<double>(run.num_stops()));
  }
  std::printf("\nmedians over %d seeds\n%-22s %9s %10s %9s %10s\n", seeds, "", "ATE_cm", "rot_deg", "RPE_cm",
              "ms/scan");
  for (std::size_t k = 0; k < rows.size(); ++k)
    std::printf("%-22s %9.2f %10.3f %9.2f %10.1f\n", rows[k].c_str(), 100.0 * bench::median(ate[k]),
                bench::median(rot[k]), 100.0 * bench::median(rpe[k]), bench::median(ms[k]));
  return 0;
}

}  // namespace

int main(int argc, char** argv) { return bench::guarded_main(argc, argv, run); }
