// Robust kernels with the estimated scale on real pairs (issue 13, docs/icp.md
// "Robust kernels whose scale follows the data"): 3dtk_dat 001→000, 002→001
// and hannover1 010→009, 100→099, 180→179 from their .pose guesses, with svd,
// point-to-plane and GICP, each with no kernel, Huber and Geman-McClure (no
// fixed scale), default stopping rules. Each run is compared with a converged
// reference of its pair: no-kernel GICP run for up to 500 iterations with only
// a tight increment rule (1e-9 rad); also with an independent reference, the
// 2009 slam6D frames for 3dtk_dat and 3DTK's loop-closed LUM result
// (hannover1_3dtk_lum/lum_000-214.tum) for hannover1 (neither is ground truth). The median nearest-neighbour distance after registration is a
// reference-free figure of the fit.
// Usage: bench_icp_kernels [threads=2] [iterations=100] [data_dir=RESCUEMAP_BENCH_DATA_DIR]
//                          [trace: pair index, minimiser name, kernel name]
// With the trace arguments only that run is made and its per-iteration trace printed.

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <exception>
#include <filesystem>
#include <limits>
#include <memory>
#include <numbers>
#include <stdexcept>
#include <string>
#include <vector>

#include "rescuemap/core/rotation.hpp"
#include "rescuemap/icp/icp.hpp"
#include "rescuemap/icp/normals.hpp"
#include "rescuemap/io/cloud_io.hpp"
#include "rescuemap/io/pose_io.hpp"
#include "rescuemap/io/trajectory_io.hpp"
#include "rescuemap/search/kdtree.hpp"
#include "bench_args.hpp"
#include "bench_stats.hpp"

#ifndef RESCUEMAP_BENCH_DATA_DIR
#define RESCUEMAP_BENCH_DATA_DIR "../shared/data"
#endif

using namespace rescuemap;
namespace fs = std::filesystem;

namespace {

struct PairSpec {
  std::string name, folder, source, target, ext;
  double min_range, max_range, max_dist;
  bool frames;  // 3dtk_dat: reference_frames_2009; hannover1: the LUM trajectory
};

struct LoadedPair {
  std::vector<Point3f> source, target_local, normals;
  std::vector<Covariance3f> target_covs, source_covs;
  Eigen::Vector3d origin;
  KdTree index;
  Transform T_init, T_frames;
  bool has_frames = false;
};

double deg(const Transform& a, const Transform& b) {
  return rotation_angle(a.inverse() * b) * 180.0 / std::numbers::pi;
}
double cm(const Transform& a, const Transform& b) { return 100.0 * (a.translation() - b.translation()).norm(); }

void load(const fs::path& data, const PairSpec& s, LoadedPair& p) {
  ReadOptions ro;
  ro.drop_non_finite = true;
  ro.min_range = s.min_range;
  ro.max_range = s.max_range;
  const fs::path dir = data / s.folder;
  p.source = read_cloud(dir / (s.source + s.ext), ro).points;
  const PointCloud target = read_cloud(dir / (s.target + s.ext), ro);
  p.origin = Eigen::Vector3d::Zero();
  for (const auto& q : target.points) p.origin += q.cast<double>();
  p.origin /= static_cast<double>(target.size());
  p.target_local.clear();
  for (const auto& q : target.points) p.target_local.push_back((q.cast<double>() - p.origin).cast<float>());
  p.index.build(p.target_local);
  NormalParams np;
  np.threads = 2;
  np.viewpoint = -p.origin;
  p.normals = estimate_normals(p.target_local, p.index, np);
  CovarianceParams cp;
  cp.threads = 2;
  p.target_covs = estimate_covariances(p.target_local, p.index, cp);
  p.source_covs = estimate_covariances(p.source, cp);
  p.T_init = read_pose(dir / (s.target + ".pose")).inverse() * read_pose(dir / (s.source + ".pose"));
  p.has_frames = true;
  if (s.frames) {
    const fs::path f = dir / "reference_frames_2009";
    p.T_frames = read_pose(f / (s.target + ".frames")).inverse() * read_pose(f / (s.source + ".frames"));
  } else {
    // Stamps are scan numbers.
    const Trajectory lum = read_trajectory(data / "hannover1_3dtk_lum" / "lum_000-214.tum");
    auto pose_of = [&](const std::string& scan) {
      const double n = std::stod(scan.substr(4));
      for (std::size_t i = 0; i < lum.size(); ++i)
        if (lum.stamps[i] == n) return lum.poses[i];
      throw std::runtime_error("lum_000-214.tum has no pose for " + scan);
    };
    p.T_frames = pose_of(s.target).inverse() * pose_of(s.source);
  }
}

IcpResult run_icp(const LoadedPair& p, const IcpParams& params) {
  RegistrationTarget t;
  t.index = &p.index;
  t.points = p.target_local;
  t.normals = p.normals;
  t.covariances = p.target_covs;
  t.origin = p.origin;
  if (params.minimizer == MinimizerKind::kGicp) return icp(t, p.source, p.source_covs, p.T_init, params);
  return icp(t, p.source, p.T_init, params);
}

double median_nn_cm(const LoadedPair& p, const Transform& T) {
  std::vector<Point3f> moved;
  moved.reserve(p.source.size());
  for (const auto& q : p.source) moved.push_back((T * q.cast<double>() - p.origin).cast<float>());
  std::vector<Neighbor> nn(moved.size());
  p.index.nearest_batch(moved, std::numeric_limits<float>::infinity(), nn, 2);
  std::vector<double> d;
  for (const auto& n : nn) d.push_back(std::sqrt(static_cast<double>(n.sq_dist)));
  return 100.0 * bench::median(d);
}

}  // namespace

int run(int argc, char** argv);

int main(int argc, char** argv) { return bench::guarded_main(argc, argv, run); }

int run(int argc, char** argv) {
  const int threads = bench::positional(argc, argv, 1, "threads", 2, 1, 256);
  const int iterations = bench::positional(argc, argv, 2, "iterations", 100, 1, 10000);
  const fs::path data = argc > 3 ? fs::path(argv[3]) : fs::path(RESCUEMAP_BENCH_DATA_DIR);
  const bool trace_one = argc > 6;
  const std::vector<PairSpec> pairs = {
      {"3dtk_dat 001>000", "3dtk_dat", "scan001", "scan000", ".3d", 0.48, 30.0, 0.25, true},
      {"3dtk_dat 002>001", "3dtk_dat", "scan002", "scan001", ".3d", 0.48, 30.0, 0.25, true},
      {"hannover1 010>009", "hannover1_scans000-065", "scan010", "scan009", ".asc", 0.0, 0.0, 0.5, false},
      {"hannover1 100>099", "hannover1_scans066-214", "scan100", "scan099", ".asc", 0.0, 0.0, 0.5, false},
      {"hannover1 180>179", "hannover1_scans066-214", "scan180", "scan179", ".asc", 0.0, 0.0, 0.5, false},
  };
  std::size_t first = 0, last = pairs.size();
  if (trace_one) {
    first = bench::parse_number<std::size_t>(argv[4], "pair", 0, pairs.size() - 1);
    last = first + 1;
  }
  std::printf("pair | minimiser | kernel | stop | iterations | error vs reference (deg / cm) | vs frames or LUM | "
              "median NN cm | last kernel parameter cm\n");
  for (std::size_t pi = first; pi < last; ++pi) {
    const PairSpec& spec = pairs[pi];
    LoadedPair p;
    load(data, spec, p);
    IcpParams ref_params;
    ref_params.minimizer = MinimizerKind::kGicp;
    ref_params.max_dist = spec.max_dist;
    ref_params.max_iterations = 500;
    ref_params.relative_mse = 0.0;
    ref_params.rotation_eps = 1e-9;
    ref_params.threads = threads;
    const IcpResult ref = run_icp(p, ref_params);
    const Transform& T_ref = ref.T_target_source;
    std::printf("%s | reference gicp | none | %s | %d | 0 / 0 | %s | %.2f | -\n", spec.name.c_str(),
                icp_stop_name(ref.stop).c_str(), ref.iterations,
                p.has_frames ? (std::to_string(deg(T_ref, p.T_frames)) + " / " + std::to_string(cm(T_ref, p.T_frames))).c_str()
                             : "-",
                median_nn_cm(p, T_ref));
    std::printf("%s | start (.pose) | - | - | 0 | %.3f / %.2f | %s | %.2f | -\n", spec.name.c_str(), deg(p.T_init, T_ref),
                cm(p.T_init, T_ref),
                p.has_frames ? (std::to_string(deg(p.T_init, p.T_frames)) + " / " + std::to_string(cm(p.T_init, p.T_frames))).c_str()
                             : "-",
                median_nn_cm(p, p.T_init));
    for (MinimizerKind mk : {MinimizerKind::kSvd, MinimizerKind::kPointToPlane, MinimizerKind::kGicp}) {
      if (trace_one && minimizer_from_name(argv[5]) != mk) continue;
      for (RobustKernel kk : {RobustKernel::kNone, RobustKernel::kHuber, RobustKernel::kGemanMcClure}) {
        if (trace_one && robust_kernel_from_name(argv[6]) != kk) continue;
        IcpParams params;
        params.minimizer = mk;
        params.kernel = kk;
        params.max_dist = spec.max_dist;
        params.max_iterations = iterations;
        params.threads = threads;
        params.trace = true;
        const IcpResult r = run_icp(p, params);
        const Transform& T = r.T_target_source;
        std::printf("%s | %s | %s | %s | %d | %.3f / %.2f | %s | %.2f | %.2f\n", spec.name.c_str(),
                    minimizer_name(mk).c_str(), robust_kernel_name(kk).c_str(), icp_stop_name(r.stop).c_str(),
                    r.iterations, deg(T, T_ref), cm(T, T_ref),
                    p.has_frames ? (std::to_string(deg(T, p.T_frames)) + " / " + std::to_string(cm(T, p.T_frames))).c_str()
                                 : "-",
                    median_nn_cm(p, T), r.trace.empty() ? 0.0 : 100.0 * r.trace.back().kernel_scale);
        if (trace_one)
          for (const IcpIteration& it : r.trace)
            std::printf("  it %3d pairs %zu mse %.6e scale %.5f\n", it.iteration, it.pairs, it.mse, it.kernel_scale);
      }
    }
    std::fflush(stdout);
  }
  return 0;
}
