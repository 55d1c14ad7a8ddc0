// bench_icp_peers: the same registration as bench_icp (3dtk_dat scan001 ->
// scan000, .pose guess, 0.25 m, exactly 50 iterations, point-to-point) with
// PCL's IterativeClosestPoint and Open3D's RegistrationICP, 1 and 2 threads
// where the peer can use them. Timings include the peer's target kd-tree build.
//
// This translation unit is compiled without -march=native and with
// EIGEN_MAX_ALIGN_BYTES=16 (Debian's PCL/Open3D are generic x86-64 builds,
// ../shared/docs/PITFALLS.md), so it links no rescuemap library: passing Eigen
// objects between the two ABIs is unsafe. It reads the 3DTK files itself with
// the same conversion as rescuemap (x = z3/100, y = −x3/100, z = y3/100;
// .pose R = Rx·Ry·Rz in degrees, conjugated by S).
//
//   build/<dir>/bench/bench_icp_peers [--data DIR] [--runs N] [--iterations N] [--filter]
//
// With --pairs PREFIX --count N it runs instead Open3D's side of the GICP peer
// comparison (issue 13) on the LiDAR pairs bench_lidar_registration writes, the
// counterpart of bench_icp_pairs (same files, same start, same correspondence
// distance and iteration cap, same output rows, pair_files.hpp):
//   gicp         RegistrationGeneralizedICP on clouds without normals: Open3D 0.16
//                estimates normals from 20 neighbours and turns them into the
//                (ε, 1, 1) covariances inside the call (timed, as ours estimates its
//                covariances inside icp())
//   gicp-precov  the same covariances set on the clouds beforehand (not timed)
//   svd          RegistrationICP, TransformationEstimationPointToPoint
// Default criteria are Open3D's (|Δfitness| < 1e-6 and |Δrmse| < 1e-6, absolute);
// --fixed sets both to 0 (exactly --iterations). OpenMP threads: --threads.
//   bench_icp_peers --pairs PREFIX --count N [--label L] [--threads T] [--runs R]
//                   [--max-dist 1.0] [--iterations 50] [--fixed] [--methods gicp,gicp-precov,svd]

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include <Eigen/Geometry>

#ifdef RESCUEMAP_HAVE_PCL
#include <pcl/kdtree/kdtree_flann.h>
#include <pcl/point_cloud.h>
#include <pcl/point_types.h>
#include <pcl/registration/icp.h>
#endif
#ifdef RESCUEMAP_HAVE_OPEN3D
#include <open3d/Open3D.h>
#endif
#ifdef _OPENMP
#include <omp.h>
#endif
#include "../bench_stats.hpp"
#include "pair_files.hpp"

namespace {
using rescuemap::bench::median;

const Eigen::Matrix3d& S() {
  static const Eigen::Matrix3d s = (Eigen::Matrix3d() << 0, 0, 1, -1, 0, 0, 0, 1, 0).finished();
  return s;
}

std::vector<Eigen::Vector3d> read_3d(const std::string& path, bool filter) {
  std::ifstream in(path);
  if (!in) {
    std::fprintf(stderr, "cannot open %s\n", path.c_str());
    std::exit(2);
  }
  std::vector<Eigen::Vector3d> pts;
  double x, y, z;
  while (in >> x >> y >> z) {
    const Eigen::Vector3d p = S() * Eigen::Vector3d(x, y, z) * 0.01;
    const double r = p.norm();
    if (filter && (r < 0.48 || r > 30.0)) continue;
    // rescuemap stores float points: round the same way.
    pts.push_back(p.cast<float>().cast<double>());
  }
  return pts;
}

Eigen::Matrix4d read_pose(const std::string& path) {
  std::ifstream in(path);
  double t[3], e[3];
  if (!(in >> t[0] >> t[1] >> t[2] >> e[0] >> e[1] >> e[2])) {
    std::fprintf(stderr, "cannot read %s\n", path.c_str());
    std::exit(2);
  }
  const double k = 3.14159265358979323846 / 180.0;
  const Eigen::Matrix3d R3 = (Eigen::AngleAxisd(e[0] * k, Eigen::Vector3d::UnitX()) *
                              Eigen::AngleAxisd(e[1] * k, Eigen::Vector3d::UnitY()) *
                              Eigen::AngleAxisd(e[2] * k, Eigen::Vector3d::UnitZ()))
                                 .toRotationMatrix();
  Eigen::Matrix4d T = Eigen::Matrix4d::Identity();
  T.topLeftCorner<3, 3>() = S() * R3 * S().transpose();
  T.topRightCorner<3, 1>() = S() * Eigen::Vector3d(t[0], t[1], t[2]) * 0.01;
  return T;
}


using Clock = std::chrono::steady_clock;
double ms(Clock::time_point a, Clock::time_point b) { return std::chrono::duration<double, std::milli>(b - a).count(); }

void print_row(const char* name, int threads, double total, double cpu, double med_nn, const Eigen::Matrix4d& T,
               const char* note) {
  std::printf("%-26s %7d %10.1f %10.1f %9.2fcm  %s\n", name, threads, total, cpu, 100.0 * med_nn, note);
  std::printf("  T_target_source row-major: ");
  for (int i = 0; i < 3; ++i)
    for (int k = 0; k < 4; ++k) std::printf("%.6f ", T(i, k));
  std::printf("\n");
}


#ifdef RESCUEMAP_HAVE_OPEN3D
namespace pf = rescuemap::bench::pairs;

// Open3D 0.16's own normal -> covariance step (GeneralizedICP.cpp,
// InitializePointCloudForGeneralizedICP): C = R diag(ε, 1, 1) Rᵀ with R the
// Rodrigues rotation taking e1 to the normal (identity where the normal is within
// acos(-0.99) of -e1). Rewritten here because Open3D does not export it, so that the
// precomputed covariances are the matrices Open3D itself would build.
std::vector<Eigen::Matrix3d> o3d_covariances_from_normals(const std::vector<Eigen::Vector3d>& normals, double eps) {
  std::vector<Eigen::Matrix3d> out(normals.size());
  const Eigen::Matrix3d C = Eigen::Vector3d(eps, 1.0, 1.0).asDiagonal();
  for (std::size_t i = 0; i < normals.size(); ++i) {
    const Eigen::Vector3d e1 = Eigen::Vector3d::UnitX();
    const Eigen::Vector3d v = e1.cross(normals[i]);
    const double c = e1.dot(normals[i]);
    Eigen::Matrix3d R = Eigen::Matrix3d::Identity();
    if (c >= -0.99) {
      Eigen::Matrix3d sv;
      sv << 0, -v.z(), v.y(), v.z(), 0, -v.x(), -v.y(), v.x(), 0;
      R += sv + sv * sv / (1.0 + c);
    }
    out[i] = R * C * R.transpose();
  }
  return out;
}

int run_pairs(const std::string& prefix, int count, const std::string& label, int threads, int runs, double max_dist,
              int iterations, bool fixed, const std::string& methods) {
  namespace reg = open3d::pipelines::registration;
#ifdef _OPENMP
  omp_set_num_threads(threads);
#else
  if (threads != 1) std::fprintf(stderr, "bench_icp_peers: built without OpenMP, --threads ignored\n");
#endif
  // Open3D 0.16's RegistrationResult has no iteration count: count its per-iteration
  // debug line ("ICP Iteration #i", Registration.cpp) through the logger instead;
  // its other debug lines are dropped, anything above debug level still goes to stderr.
  static int iteration_lines = 0;
  open3d::utility::Logger::GetInstance().SetPrintFunction([](const std::string& msg) {
    if (msg.find("Iteration #") != std::string::npos) ++iteration_lines;
    else if (msg.find("DEBUG") == std::string::npos) std::fprintf(stderr, "%s\n", msg.c_str());
  });
  open3d::utility::SetVerbosityLevel(open3d::utility::VerbosityLevel::Debug);
  const auto want = [&](const std::string& m) { return ("," + methods + ",").find("," + m + ",") != std::string::npos; };
  const reg::ICPConvergenceCriteria criteria =
      fixed ? reg::ICPConvergenceCriteria(0.0, 0.0, iterations) : reg::ICPConvergenceCriteria(1e-6, 1e-6, iterations);
  for (int s = 0; s < count; ++s) {
    const pf::Pair pair = pf::read_pair(prefix, s);
    const open3d::geometry::PointCloud tgt(pair.target), src(pair.source);
    for (const char* method : {"gicp", "gicp-precov", "svd"}) {
      if (!want(method)) continue;
      const std::string m = method;
      const reg::TransformationEstimationForGeneralizedICP gicp_est;  // ε = 1e-3, L2 loss
      open3d::geometry::PointCloud tgt_c = tgt, src_c = src;
      if (m == "gicp-precov") {  // not timed: what a caller that caches covariances pays once
        tgt_c.EstimateNormals(open3d::geometry::KDTreeSearchParamKNN(20));
        src_c.EstimateNormals(open3d::geometry::KDTreeSearchParamKNN(20));
        tgt_c.covariances_ = o3d_covariances_from_normals(tgt_c.normals_, gicp_est.epsilon_);
        src_c.covariances_ = o3d_covariances_from_normals(src_c.normals_, gicp_est.epsilon_);
      }
      for (int r = 0; r < runs; ++r) {
        iteration_lines = 0;
        const double c0 = pf::process_cpu_ms();
        const auto t0 = Clock::now();
        reg::RegistrationResult res;
        if (m == "svd")
          res = reg::RegistrationICP(src_c, tgt_c, max_dist, Eigen::Matrix4d::Identity(),
                                     reg::TransformationEstimationPointToPoint(false), criteria);
        else
          res = reg::RegistrationGeneralizedICP(src_c, tgt_c, max_dist, Eigen::Matrix4d::Identity(), gicp_est,
                                                criteria);
        const double wall = ms(t0, Clock::now());
        const double cpu = pf::process_cpu_ms() - c0;
        double te = 0.0, re = 0.0;
        pf::pose_error(res.transformation_, pair.T_true, te, re);
        pf::print_row("open3d", label, s, method, threads, r, iteration_lines, te, re, wall, cpu);
      }
    }
  }
  open3d::utility::SetVerbosityLevel(open3d::utility::VerbosityLevel::Warning);
  return 0;
}
#endif

}  // namespace

int main(int argc, char** argv) {
  std::string data = RESCUEMAP_BENCH_DATA_DIR "/3dtk_dat";
  int runs = 5, iterations = 50;
  bool filter = false;
  std::string pairs, label = "pairs", methods = "gicp,gicp-precov,svd";
  int count = 1, threads = 1;
  double max_dist = 1.0;
  bool fixed = false;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--pairs" && i + 1 < argc) pairs = argv[++i];
    else if (a == "--count" && i + 1 < argc) count = std::atoi(argv[++i]);
    else if (a == "--label" && i + 1 < argc) label = argv[++i];
    else if (a == "--threads" && i + 1 < argc) threads = std::atoi(argv[++i]);
    else if (a == "--max-dist" && i + 1 < argc) max_dist = std::atof(argv[++i]);
    else if (a == "--methods" && i + 1 < argc) methods = argv[++i];
    else if (a == "--fixed") fixed = true;
    else if (a == "--data" && i + 1 < argc) data = argv[++i];
    else if (a == "--runs" && i + 1 < argc) runs = std::atoi(argv[++i]);
    else if (a == "--iterations" && i + 1 < argc) iterations = std::atoi(argv[++i]);
    else if (a == "--filter") filter = true;
    else {
      std::fprintf(stderr,
                   "usage: bench_icp_peers [--data DIR] [--runs N(5)] [--iterations N(50)] [--filter]\n"
                   "       bench_icp_peers --pairs PREFIX --count N [--label L] [--threads T] [--runs R] "
                   "[--max-dist M] [--iterations N] [--fixed] [--methods gicp,gicp-precov,svd]\n");
      return 2;
    }
  }
  if (!pairs.empty()) {
#ifdef RESCUEMAP_HAVE_OPEN3D
    if (count < 1 || threads < 1 || runs < 1) {
      std::fprintf(stderr, "bench_icp_peers: --count, --threads and --runs must be positive\n");
      return 2;
    }
    return run_pairs(pairs, count, label, threads, runs, max_dist, iterations, fixed, methods);
#else
    std::fprintf(stderr, "bench_icp_peers: --pairs needs Open3D (libopen3d-dev not found at configure time)\n");
    return 2;
#endif
  }
  const auto target = read_3d(data + "/scan000.3d", filter);
  const auto source = read_3d(data + "/scan001.3d", filter);
  const Eigen::Matrix4d T_init = read_pose(data + "/scan000.pose").inverse() * read_pose(data + "/scan001.pose");
  std::printf("bench_icp_peers: scan001 -> scan000, %zu -> %zu points, 0.25 m, %d iterations, %d runs (median)\n",
              source.size(), target.size(), iterations, runs);
  // cpu_ms: process CPU time (all threads), the load-independent figure on a shared machine.
  std::printf("%-26s %7s %10s %10s %11s\n", "method", "threads", "total_ms", "cpu_ms", "median_nn");

#ifdef RESCUEMAP_HAVE_PCL
  {
    pcl::PointCloud<pcl::PointXYZ>::Ptr tgt(new pcl::PointCloud<pcl::PointXYZ>), src(new pcl::PointCloud<pcl::PointXYZ>);
    for (const auto& p : target) tgt->push_back(pcl::PointXYZ(float(p.x()), float(p.y()), float(p.z())));
    for (const auto& p : source) src->push_back(pcl::PointXYZ(float(p.x()), float(p.y()), float(p.z())));
    std::vector<double> t, cpu;
    Eigen::Matrix4d T = Eigen::Matrix4d::Identity();
    int state = -1;
    for (int r = 0; r < runs; ++r) {
      const std::clock_t c0 = std::clock();
      const auto t0 = Clock::now();
      pcl::IterativeClosestPoint<pcl::PointXYZ, pcl::PointXYZ> icp;
      icp.setInputSource(src);
      icp.setInputTarget(tgt);
      icp.setMaxCorrespondenceDistance(0.25);
      icp.setMaximumIterations(iterations);
      icp.setTransformationEpsilon(0.0);       // never stop on a small step
      icp.setEuclideanFitnessEpsilon(-1.0);    // never stop on a small relative MSE change
      pcl::PointCloud<pcl::PointXYZ> out;
      icp.align(out, T_init.cast<float>());
      t.push_back(ms(t0, Clock::now()));
      cpu.push_back(1000.0 * double(std::clock() - c0) / CLOCKS_PER_SEC);
      T = icp.getFinalTransformation().cast<double>();
      state = static_cast<int>(icp.getConvergeCriteria()->getConvergenceState());
    }
    pcl::KdTreeFLANN<pcl::PointXYZ> kd;
    kd.setInputCloud(tgt);
    std::vector<double> d;
    std::vector<int> idx(1);
    std::vector<float> sq(1);
    for (const auto& p : source) {
      const Eigen::Vector3d q = T.topLeftCorner<3, 3>() * p + T.topRightCorner<3, 1>();
      kd.nearestKSearch(pcl::PointXYZ(float(q.x()), float(q.y()), float(q.z())), 1, idx, sq);
      d.push_back(std::sqrt(sq[0]));
    }
    char note[64];
    std::snprintf(note, sizeof note, "convergence state %d (1 = iterations)", state);
    print_row("PCL IterativeClosestPoint", 1, median(t), median(cpu), median(d), T, note);
  }
#else
  std::printf("PCL: not built (libpcl-dev not found)\n");
#endif

#ifdef RESCUEMAP_HAVE_OPEN3D
  {
    namespace reg = open3d::pipelines::registration;
    open3d::geometry::PointCloud tgt(target), src(source);
    for (int threads : {1, 2}) {
#ifdef _OPENMP
      omp_set_num_threads(threads);
#endif
      std::vector<double> t, cpu;
      reg::RegistrationResult res;
      for (int r = 0; r < runs; ++r) {
        const std::clock_t c0 = std::clock();
        const auto t0 = Clock::now();
        // Relative criteria 0: exactly max_iteration iterations (PITFALLS.md).
        res = reg::RegistrationICP(src, tgt, 0.25, T_init, reg::TransformationEstimationPointToPoint(false),
                                   reg::ICPConvergenceCriteria(0.0, 0.0, iterations));
        t.push_back(ms(t0, Clock::now()));
        cpu.push_back(1000.0 * double(std::clock() - c0) / CLOCKS_PER_SEC);
      }
      open3d::geometry::KDTreeFlann kd(tgt);
      std::vector<double> d;
      std::vector<int> idx;
      std::vector<double> sq;
      const Eigen::Matrix4d& T = res.transformation_;
      for (const auto& p : source) {
        const Eigen::Vector3d q = T.topLeftCorner<3, 3>() * p + T.topRightCorner<3, 1>();
        kd.SearchKNN(q, 1, idx, sq);
        d.push_back(std::sqrt(sq[0]));
      }
      char note[96];
      std::snprintf(note, sizeof note, "fitness %.3f, inlier rmse %.2f cm", res.fitness_, 100.0 * res.inlier_rmse_);
      print_row("Open3D RegistrationICP", threads, median(t), median(cpu), median(d), T, note);
    }
  }
#else
  std::printf("Open3D: not built (libopen3d-dev not found)\n");
#endif
  return 0;
}
