// Simulated multi-lap runs (issue 12): the robot drives `laps` times round the
// arena's lane loop (path.laps), odometry drift and slip accumulating; the run is
// mapped (metascan or pairwise) without and with online loop closing (MapperParams::loop)
// and compared with the ground truth: ATE over the run and per lap (the RMSE of
// each lap's stops under the run's one SE(3) alignment), and the drift at the end
// of each lap (the lap's last stop relative to stop 0, no alignment).
//
//   bench_sim_laps [laps=3] [seeds=3] [first_seed=1] [threads=2] [strategy=metascan|pairwise]
//                  [scanner=full|coarse] [arena=default|long]
//   (default noise; "coarse": 1° steps at 10 Hz, about 20k beams per stop instead of 120k,
//   the scanner of tests/mapping's multi-lap test; "long": blocks 7.2 m long instead of
//   2.4 m, a 41 m lane loop of long corridors that the 5.6 m scanner sees only a part of,
//   so that the metascan, too, drifts along a lap)
//
// Prints one block per seed and the medians over the seeds (docs/mapping.md,
// "Simulated multi-lap run"); BENCH_LOOP_EVENTS=1 also lists every loop candidate
// of the run with closing and what became of it. The mapper settings are the demo's
// (profiles/demo.yaml), loop closing at its defaults.

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include <fmt/core.h>

#include "bench_args.hpp"
#include "bench_stats.hpp"
#include "rescuemap/core/rotation.hpp"
#include "rescuemap/core/units.hpp"
#include "rescuemap/eval/trajectory_error.hpp"
#include "rescuemap/mapping/mapper.hpp"
#include "rescuemap/sim/robot_run.hpp"
#include "map_config.hpp"

using namespace rescuemap;

namespace {

struct LapsResult {
  double ate = 0.0;                 // m, rmse over the run
  std::vector<double> lap_ate;      // m, rmse per lap
  std::vector<double> lap_drift;    // m, end of lap vs stop 0, no alignment
  double rot_deg = 0.0;             // rmse
  double rpe = 0.0;                 // m
  int closures = 0;
  int loop_edges = 0;
  double time_s = 0.0;
};

// lap of stop i: by arc length along the lane loop; the final part loop (path.loops − 1)
// counts with the last lap.
std::vector<int> lap_of_stops(const RobotRun& run) {
  const auto& loop = run.arena().loop;
  double perimeter = 0.0;
  for (std::size_t i = 0; i < loop.size(); ++i) perimeter += (loop[(i + 1) % loop.size()] - loop[i]).norm();
  std::vector<int> lap(run.num_stops());
  for (std::size_t i = 0; i < lap.size(); ++i)
    lap[i] = std::min(run.params().path.laps - 1,
                      static_cast<int>(std::floor(static_cast<double>(i) * run.params().path.stop_spacing_m /
                                                  perimeter + 1e-9)));
  return lap;
}

LapsResult evaluate(const std::vector<Transform>& est, const std::vector<Transform>& truth,
                    const std::vector<int>& lap, int laps) {
  TrajectoryErrorParams ep;
  ep.alignment = Alignment::kSe3;
  const TrajectoryErrorResult e = trajectory_error(est, truth, associate_by_index(est.size(), truth.size()), ep);
  LapsResult r;
  r.ate = e.ate_trans.rmse;
  r.rot_deg = e.ate_rot.rmse;
  r.rpe = e.rpe_trans.rmse;
  r.lap_ate.assign(static_cast<std::size_t>(laps), 0.0);
  r.lap_drift.assign(static_cast<std::size_t>(laps), 0.0);
  std::vector<int> count(static_cast<std::size_t>(laps), 0);
  for (std::size_t k = 0; k < e.pairs.size(); ++k) {
    const auto l = static_cast<std::size_t>(lap[e.pairs[k].estimate_index]);
    r.lap_ate[l] += e.ate_trans_per_pair[k] * e.ate_trans_per_pair[k];
    ++count[l];
  }
  for (std::size_t l = 0; l < r.lap_ate.size(); ++l) r.lap_ate[l] = count[l] ? std::sqrt(r.lap_ate[l] / count[l]) : 0.0;
  for (std::size_t i = 0; i < est.size(); ++i) {
    const bool last_of_lap = i + 1 == est.size() || lap[i + 1] != lap[i];
    if (!last_of_lap) continue;
    const Transform rel_est = est[0].inverse() * est[i], rel_true = truth[0].inverse() * truth[i];
    r.lap_drift[static_cast<std::size_t>(lap[i])] = translation_norm(rel_true.inverse() * rel_est);
  }
  return r;
}

// The demo's mapper settings, read from the profile the demo carries (profiles/demo.yaml).
MapperParams demo_mapper(Strategy strategy, int threads, bool loop) {
  app::MapConfig c;
  app::load_map_profile(std::filesystem::path(RESCUEMAP_PROFILES_DIR) / "demo.yaml", c);
  // BENCH_MAP_YAML: profile keys over the demo's, e.g. "loop: {refine: true}".
  if (const char* extra = std::getenv("BENCH_MAP_YAML")) app::apply_map_yaml_text(extra, c, "BENCH_MAP_YAML");
  MapperParams mp = c.mapper;
  mp.strategy = strategy;
  mp.threads = threads;
  mp.loop.enabled = loop;
  mp.validate();
  return mp;
}

std::string laps_cells(const std::vector<double>& v) {
  std::string s;
  for (double x : v) s += fmt::format(" {:6.1f}", 100.0 * x);
  return s;
}

}  // namespace

int main(int argc, char** argv) {
  const int laps = bench::positional<int>(argc, argv, 1, "laps", 3, 1, 50);
  const int seeds = bench::positional<int>(argc, argv, 2, "seeds", 3, 1, 1000);
  const auto first_seed = bench::positional<std::uint64_t>(argc, argv, 3, "first_seed", 1, 0, UINT64_MAX / 2);
  const int threads = bench::positional<int>(argc, argv, 4, "threads", 2, 1, 256);
  const std::string strategy_name_arg = argc > 5 ? argv[5] : "metascan";
  if (strategy_name_arg != "metascan" && strategy_name_arg != "pairwise")
    bench::usage_error("strategy = '" + strategy_name_arg + "' must be metascan or pairwise");
  const Strategy strategy = strategy_from_name(strategy_name_arg);
  const std::string scanner = argc > 6 ? argv[6] : "full";
  if (scanner != "full" && scanner != "coarse") bench::usage_error("scanner = '" + scanner + "' must be full or coarse");
  const std::string arena = argc > 7 ? argv[7] : "default";
  if (arena != "default" && arena != "long") bench::usage_error("arena = '" + arena + "' must be default or long");
  SimulationParams sim;
  if (arena == "long") sim.arena.block_length = 7.2;
  if (scanner == "coarse") {
    sim.sensor.scanner.step_deg = 1.0;
    sim.sensor.scanner.scan_rate_hz = 10.0;
  }
  sim.path.laps = laps;
  sim.threads = threads;
  sim.validate();

  std::vector<double> med_odo, med_off, med_on;
  std::vector<std::vector<double>> lap_off(static_cast<std::size_t>(laps)), lap_on(static_cast<std::size_t>(laps)),
      drift_odo(static_cast<std::size_t>(laps)), drift_off(static_cast<std::size_t>(laps)),
      drift_on(static_cast<std::size_t>(laps));
  for (int s = 0; s < seeds; ++s) {
    const std::uint64_t seed = first_seed + static_cast<std::uint64_t>(s);
    const auto t0 = std::chrono::steady_clock::now();
    const RobotRun run(sim, seed);
    std::vector<SimulatedStop> stops;
    for (std::size_t i = 0; i < run.num_stops(); ++i) stops.push_back(run.stop(i));
    const double t_sim = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    std::vector<Transform> truth, odo;
    for (const SimulatedStop& st : stops) {
      truth.push_back(st.T_world_robot_true);
      odo.push_back(st.T_odom_robot);
    }
    const std::vector<int> lap = lap_of_stops(run);
    const LapsResult r_odo = evaluate(odo, truth, lap, laps);
    LapsResult r[2];
    for (int loop = 0; loop < 2; ++loop) {
      const auto t1 = std::chrono::steady_clock::now();
      Mapper mapper(demo_mapper(strategy, threads, loop == 1));
      for (const SimulatedStop& st : stops) mapper.add_scan(ScanInput{st.cloud, st.T_odom_robot, st.stamp});
      mapper.finish();
      std::vector<Transform> est;
      for (std::size_t i = 0; i < stops.size(); ++i) est.push_back(mapper.pose(static_cast<int>(i)));
      r[loop] = evaluate(est, truth, lap, laps);
      r[loop].time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t1).count();
      r[loop].closures = mapper.loop_closures();
      for (const ScanReport& rep : mapper.reports()) r[loop].loop_edges += rep.loop_edges;
      if (loop == 1 && std::getenv("BENCH_LOOP_EVENTS") != nullptr)
        for (const LoopEvent& ev : mapper.loop_events())
          fmt::print("    loop {}-{} {} {}: overlap {:.2f}, correction {:.3f} m {:.2f} deg\n", ev.i, ev.j, ev.source,
                     ev.outcome, ev.inlier_ratio, ev.correction_m, ev.correction_deg);
    }
    fmt::print("seed {}: {} laps, {} stops, {} slip events, simulated in {:.1f} s\n", seed, laps, stops.size(),
               run.slip_events(), t_sim);
    fmt::print("  {:<22} {:>8} {:>8} {:>8} | ATE per lap [cm]{:>{}} | drift at lap end [cm]\n", "", "ATE[cm]",
               "rot[deg]", "time[s]", "", std::max(0, 7 * laps - 16));
    fmt::print("  {:<22} {:8.2f} {:8.2f} {:>8} |{} |{}\n", "odometry", 100 * r_odo.ate, r_odo.rot_deg, "-",
               laps_cells(r_odo.lap_ate), laps_cells(r_odo.lap_drift));
    const std::string names[2] = {strategy_name_arg + " --no-loop", strategy_name_arg + " + loop"};
    for (int loop = 0; loop < 2; ++loop)
      fmt::print("  {:<22} {:8.2f} {:8.2f} {:8.1f} |{} |{}   closures {}, loop edges {}\n", names[loop],
                 100 * r[loop].ate, r[loop].rot_deg, r[loop].time_s, laps_cells(r[loop].lap_ate),
                 laps_cells(r[loop].lap_drift), r[loop].closures, r[loop].loop_edges);
    std::fflush(stdout);
    med_odo.push_back(r_odo.ate);
    med_off.push_back(r[0].ate);
    med_on.push_back(r[1].ate);
    for (std::size_t l = 0; l < static_cast<std::size_t>(laps); ++l) {
      lap_off[l].push_back(r[0].lap_ate[l]);
      lap_on[l].push_back(r[1].lap_ate[l]);
      drift_odo[l].push_back(r_odo.lap_drift[l]);
      drift_off[l].push_back(r[0].lap_drift[l]);
      drift_on[l].push_back(r[1].lap_drift[l]);
    }
  }
  auto medians = [](const std::vector<std::vector<double>>& v) {
    std::vector<double> m;
    for (const auto& x : v) m.push_back(bench::median(x));
    return m;
  };
  fmt::print("\nmedians over {} seeds ({} laps):\n", seeds, laps);
  fmt::print("  {:<22} ATE {:6.2f} cm, drift at lap end [cm]{}\n", "odometry", 100 * bench::median(med_odo),
             laps_cells(medians(drift_odo)));
  fmt::print("  {:<22} ATE {:6.2f} cm, per lap [cm]{}, drift at lap end [cm]{}\n", strategy_name_arg + " --no-loop",
             100 * bench::median(med_off), laps_cells(medians(lap_off)), laps_cells(medians(drift_off)));
  fmt::print("  {:<22} ATE {:6.2f} cm, per lap [cm]{}, drift at lap end [cm]{}\n", strategy_name_arg + " + loop",
             100 * bench::median(med_on), laps_cells(medians(lap_on)), laps_cells(medians(drift_on)));
  return 0;
}
