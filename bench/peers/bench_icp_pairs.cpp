// bench_icp_pairs: rescuemap's side of the GICP / point-to-point peer comparison
// (issue 13, docs/benchmarks.md "GICP against Open3D"). Registers the LiDAR pairs
// written by bench_lidar_registration (PREFIX_<s>_{target,source}.xyz, ground truth
// PREFIX_<s>_T_target_source.txt) from the identity, the way `rescuemap register`
// and the mapper configure the minimisers: GICP with covariances from k = 20
// neighbours (ε = 1e-3), point-to-point with SVD; IcpParams defaults otherwise.
// Methods (each timed per pair, everything a caller pays for included):
//   gicp         target kd-tree + both clouds' covariances (icp() estimates them) + ICP
//   gicp-precov  target kd-tree + ICP, covariances estimated beforehand (cached, as
//                the mapper caches the map's)
//   svd          target kd-tree + point-to-point ICP
// --fixed switches every stopping rule off (exactly --iterations iterations), for a
// per-iteration comparison. Output: one tab-separated `row` line per pair, method
// and run (pair_files.hpp), the same columns bench_icp_peers --pairs prints.
//
//   bench_icp_pairs --pairs PREFIX --count N [--label L] [--threads T] [--runs R]
//                   [--max-dist 1.0] [--iterations 50] [--fixed] [--methods gicp,gicp-precov,svd]

#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

#include "rescuemap/icp/covariances.hpp"
#include "rescuemap/icp/icp.hpp"
#include "rescuemap/search/kdtree.hpp"
#include "../bench_stats.hpp"
#include "pair_files.hpp"

using namespace rescuemap;
namespace pf = rescuemap::bench::pairs;

namespace {

std::vector<Point3f> to_float(const std::vector<Eigen::Vector3d>& v) {
  std::vector<Point3f> out;
  out.reserve(v.size());
  for (const auto& p : v) out.push_back(p.cast<float>());
  return out;
}

}  // namespace

int main(int argc, char** argv) {
  std::string prefix, label = "pairs", methods = "gicp,gicp-precov,svd";
  int count = 1, threads = 1, runs = 1, iterations = 50;
  double max_dist = 1.0;
  bool fixed = false;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--pairs" && i + 1 < argc) prefix = argv[++i];
    else if (a == "--count" && i + 1 < argc) count = std::atoi(argv[++i]);
    else if (a == "--label" && i + 1 < argc) label = argv[++i];
    else if (a == "--threads" && i + 1 < argc) threads = std::atoi(argv[++i]);
    else if (a == "--runs" && i + 1 < argc) runs = std::atoi(argv[++i]);
    else if (a == "--max-dist" && i + 1 < argc) max_dist = std::atof(argv[++i]);
    else if (a == "--iterations" && i + 1 < argc) iterations = std::atoi(argv[++i]);
    else if (a == "--methods" && i + 1 < argc) methods = argv[++i];
    else if (a == "--fixed") fixed = true;
    else {
      std::fprintf(stderr,
                   "usage: bench_icp_pairs --pairs PREFIX --count N [--label L] [--threads T] [--runs R] "
                   "[--max-dist M] [--iterations N] [--fixed] [--methods gicp,gicp-precov,svd]\n");
      return 2;
    }
  }
  if (prefix.empty() || count < 1 || threads < 1 || runs < 1) {
    std::fprintf(stderr, "bench_icp_pairs: --pairs PREFIX and positive --count/--threads/--runs are required\n");
    return 2;
  }
  const auto want = [&](const std::string& m) { return ("," + methods + ",").find("," + m + ",") != std::string::npos; };
  try {
    for (int s = 0; s < count; ++s) {
      const pf::Pair pair = pf::read_pair(prefix, s);
      const std::vector<Point3f> target = to_float(pair.target), source = to_float(pair.source);
      for (const char* method : {"gicp", "gicp-precov", "svd"}) {
        if (!want(method)) continue;
        const std::string m = method;
        IcpParams p;
        p.minimizer = m == "svd" ? MinimizerKind::kSvd : MinimizerKind::kGicp;
        p.max_dist = max_dist;
        p.max_iterations = iterations;
        p.threads = threads;
        p.covariance.threads = threads;  // as register_command.cpp sets it
        if (fixed) {
          p.relative_mse = 0.0;
          p.rotation_eps = 0.0;
          p.epsilon = 0.0;
        }
        // gicp-precov: the covariances a caller caches (register_command.cpp, map_store.cpp), outside the timing.
        std::vector<Covariance3f> target_covs, source_covs;
        if (m == "gicp-precov") {
          KdTree t;
          t.build(target);
          target_covs = estimate_covariances(target, t, p.covariance);
          source_covs = estimate_covariances(source, p.covariance);
        }
        for (int r = 0; r < runs; ++r) {
          const double c0 = pf::process_cpu_ms();
          const double t0 = rescuemap::bench::now_s();
          KdTree tree;
          tree.build(target);
          RegistrationTarget tg;
          tg.index = &tree;
          tg.points = target;
          tg.covariances = target_covs;
          const IcpResult res = m == "gicp-precov" ? icp(tg, source, source_covs, Transform::Identity(), p)
                                                   : icp(tg, source, Transform::Identity(), p);
          const double wall = 1e3 * (rescuemap::bench::now_s() - t0);
          const double cpu = pf::process_cpu_ms() - c0;
          double te = 0.0, re = 0.0;
          pf::pose_error(res.T_target_source.matrix(), pair.T_true, te, re);
          pf::print_row("rescuemap", label, s, method, threads, r, res.iterations, te, re, wall, cpu);
        }
      }
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "bench_icp_pairs: %s\n", e.what());
    return 1;
  }
  return 0;
}
