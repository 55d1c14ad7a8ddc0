// bench_icp_basin: basin of convergence of ICP on the Stanford bunny,
// bun045 -> bun000 (ground truth from bun.conf, conjugated quaternion).
//
// For each perturbation size, `--starts` seeded random starts T_true·Δ, Δ a
// rotation of exactly θ about a random axis through the source centroid plus a
// translation of exactly τ in a random direction; a start "converges" when the
// result is within 0.2° and 1 mm of the truth. Reported: the share of
// converging starts per size, for a fixed correspondence distance and for a
// shrinking schedule, sweeping θ (τ = 0) and τ (θ = 0); and the registration
// from identity (34.3° off) with coarse-to-fine schedules.
//
//   build/<dir>/bench/bench_icp_basin [--data DIR] [--starts N(100)] [--step N(4)] [--threads N(2)]

#include <cstdlib>
#include <exception>
#include <filesystem>
#include <numbers>
#include <random>
#include <string>
#include <vector>

#include <fmt/core.h>

#include "rescuemap/core/rotation.hpp"
#include "rescuemap/core/transform.hpp"
#include "rescuemap/icp/icp.hpp"
#include "rescuemap/io/cloud_io.hpp"
#include "rescuemap/io/trajectory_io.hpp"
#include "rescuemap/search/factory.hpp"
#include "bench_args.hpp"

namespace {

using namespace rescuemap;
namespace fs = std::filesystem;

struct Schedule {
  const char* name;
  double max_dist, shrink, min_dist;
  int iterations;
};

IcpParams params_of(const Schedule& s, int threads) {
  IcpParams p;
  p.max_dist = s.max_dist;
  p.shrink = s.shrink;
  p.min_dist = s.min_dist;
  p.max_iterations = s.iterations;
  p.epsilon = 1e-12;
  p.threads = threads;
  return p;
}

}  // namespace

int run(int argc, char** argv) {
  fs::path data = fs::path(RESCUEMAP_BENCH_DATA_DIR) / "stanford_bunny";
  int starts = 100, step = 4, threads = 2;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--data" && i + 1 < argc) data = argv[++i];
    else if (a == "--starts" && i + 1 < argc) starts = rescuemap::bench::parse_number(argv[++i], "--starts", 1, 100000);
    else if (a == "--step" && i + 1 < argc) step = rescuemap::bench::parse_number(argv[++i], "--step", 1, 1000);
    else if (a == "--threads" && i + 1 < argc) threads = rescuemap::bench::parse_number(argv[++i], "--threads", 1, 256);
    else {
      fmt::print(stderr, "usage: bench_icp_basin [--data DIR] [--starts N(100)] [--step N(4): use every Nth source point] "
                         "[--threads N(2)]\n");
      return 2;
    }
  }
  const Trajectory tr = read_trajectory(data / "bun.conf");
  Transform T000 = Transform::Identity(), T045 = Transform::Identity();
  for (std::size_t i = 0; i < tr.size(); ++i) {
    const std::string stem = fs::path(tr.names[i]).stem().string();
    if (stem == "bun000") T000 = tr.poses[i];
    if (stem == "bun045") T045 = tr.poses[i];
  }
  const Transform T_true = T000.inverse() * T045;
  const std::vector<Point3f> target = read_cloud(data / "bun000.ply").points;
  std::vector<Point3f> source;
  {
    const std::vector<Point3f> all = read_cloud(data / "bun045.ply").points;
    for (std::size_t i = 0; i < all.size(); i += static_cast<std::size_t>(step)) source.push_back(all[i]);
  }
  auto index = make_nn_index("kdtree");
  index->build(target);
  RegistrationTarget tg;
  tg.index = index.get();
  tg.points = target;
  Eigen::Vector3d c = Eigen::Vector3d::Zero();
  for (const auto& p : source) c += p.cast<double>();
  c /= static_cast<double>(source.size());

  auto ok = [&](const Transform& T) {
    return rotation_angle(T.inverse() * T_true) * 180.0 / std::numbers::pi < 0.2 &&
           (T.translation() - T_true.translation()).norm() < 0.001;
  };
  auto share = [&](const Schedule& s, double deg, double m, std::uint64_t seed) {
    std::mt19937_64 rng(seed);
    std::normal_distribution<double> g(0.0, 1.0);
    int good = 0;
    for (int k = 0; k < starts; ++k) {
      const Eigen::Vector3d axis = Eigen::Vector3d(g(rng), g(rng), g(rng)).normalized();
      const Eigen::Vector3d dir = Eigen::Vector3d(g(rng), g(rng), g(rng)).normalized();
      const Eigen::Matrix3d R = rotation_from_rotation_vector(axis * deg * std::numbers::pi / 180.0);
      const Transform T_init = T_true * make_transform(R, c - R * c + m * dir);
      if (ok(icp(tg, source, T_init, params_of(s, threads)).T_target_source)) ++good;
    }
    return 100.0 * good / starts;
  };

  const std::vector<Schedule> schedules{{"fixed 2 cm", 0.02, 1.0, 0.0, 100},
                                        {"fixed 5 cm", 0.05, 1.0, 0.0, 100},
                                        {"shrink 5 cm->2.5 mm x0.85", 0.05, 0.85, 0.0025, 100},
                                        {"shrink 10 cm->2.5 mm x0.9", 0.10, 0.9, 0.0025, 150}};
  fmt::print("bench_icp_basin: bun045 -> bun000, {} source / {} target points, {} starts per size, svd, "
             "success = within 0.2 deg and 1 mm of bun.conf\n", source.size(), target.size(), starts);
  const std::vector<double> degs{5, 10, 15, 20, 25, 30, 40, 50, 60};
  const std::vector<double> cms{0.5, 1, 2, 3, 5, 7, 10};
  for (const Schedule& s : schedules) {
    fmt::print("\n{} (max {} iterations)\n  rotation (deg, translation 0): ", s.name, s.iterations);
    double best_deg = 0;
    for (double d : degs) {
      const double pc = share(s, d, 0.0, 1000 + static_cast<std::uint64_t>(d));
      fmt::print("{}:{:.0f}% ", d, pc);
      if (pc < 95.0) break;
      best_deg = d;
    }
    fmt::print("\n  translation (cm, rotation 0):   ");
    double best_cm = 0;
    for (double cm : cms) {
      const double pc = share(s, 0.0, cm / 100.0, 2000 + static_cast<std::uint64_t>(cm * 10));
      fmt::print("{}:{:.0f}% ", cm, pc);
      if (pc < 95.0) break;
      best_cm = cm;
    }
    fmt::print("\n  largest size with >= 95 %: rotation {} deg, translation {} cm\n", best_deg, best_cm);
  }

  fmt::print("\nfrom identity (34.3 deg, {:.1f} cm off the truth):\n", 100.0 * T_true.translation().norm());
  const std::vector<Schedule> c2f{{"fixed 5 mm", 0.005, 1.0, 0.0, 200},
                                  {"fixed 5 cm", 0.05, 1.0, 0.0, 200},
                                  {"shrink 5 cm->2.5 mm x0.95", 0.05, 0.95, 0.0025, 300},
                                  {"shrink 10 cm->2.5 mm x0.95", 0.10, 0.95, 0.0025, 300},
                                  {"shrink 20 cm->2.5 mm x0.97", 0.20, 0.97, 0.0025, 400}};
  for (const Schedule& s : c2f) {
    const IcpResult r = icp(tg, source, Transform::Identity(), params_of(s, threads));
    fmt::print("  {:<28} error {:7.3f} deg {:7.2f} mm, {} iterations, {}\n", s.name,
               rotation_angle(r.T_target_source.inverse() * T_true) * 180.0 / std::numbers::pi,
               1000.0 * (r.T_target_source.translation() - T_true.translation()).norm(), r.iterations,
               ok(r.T_target_source) ? "converged to the truth" : "wrong");
  }
  return 0;
}

int main(int argc, char** argv) {
  try {
    return run(argc, argv);
  } catch (const std::exception& e) {  // bad --data or unreadable files: say so, exit 2
    fmt::print(stderr, "bench_icp_basin: error: {}\n", e.what());
    return 2;
  }
}
