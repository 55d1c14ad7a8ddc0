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
#include "../bench_stats.hpp"
#endif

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

}  // namespace

int main(int argc, char** argv) {
  std::string data = RESCUEMAP_BENCH_DATA_DIR "/3dtk_dat";
  int runs = 5, iterations = 50;
  bool filter = false;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--data" && i + 1 < argc) data = argv[++i];
    else if (a == "--runs" && i + 1 < argc) runs = std::atoi(argv[++i]);
    else if (a == "--iterations" && i + 1 < argc) iterations = std::atoi(argv[++i]);
    else if (a == "--filter") filter = true;
    else {
      std::fprintf(stderr, "usage: bench_icp_peers [--data DIR] [--runs N(5)] [--iterations N(50)] [--filter]\n");
      return 2;
    }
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
