#pragma once
// Reading the LiDAR pairs that `bench_lidar_registration SEEDS SCENE 1 0 1.0 50 VOXEL PREFIX`
// writes (PREFIX_<s>_target.xyz, PREFIX_<s>_source.xyz, PREFIX_<s>_T_target_source.txt),
// shared by the two sides of the GICP peer comparison: bench_icp_pairs (rescuemap) and
// bench_icp_peers --pairs (Open3D), which must not link each other (the peers are
// generic x86-64 builds, see bench/CMakeLists.txt). Header-only, Eigen + std only, so
// it compiles under either ABI. Both sides read the same files, so both register
// bit-identical float points (the .xyz text is the shortest round-trip float form).

#include <time.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace rescuemap::bench::pairs {

struct Pair {
  std::vector<Eigen::Vector3d> target, source;  // float values, widened
  Eigen::Matrix4d T_true = Eigen::Matrix4d::Identity();  // T_target_source, ground truth
};

inline std::vector<Eigen::Vector3d> read_xyz(const std::string& path) {
  std::ifstream in(path);
  if (!in) {
    std::fprintf(stderr, "cannot open %s\n", path.c_str());
    std::exit(2);
  }
  std::vector<Eigen::Vector3d> pts;
  std::string line;
  while (std::getline(in, line)) {
    std::istringstream ls(line);
    float x, y, z;  // the writer's shortest float form: parse as float to get the same float back
    if (ls >> x >> y >> z) pts.emplace_back(x, y, z);  // a 4th column (intensity) is ignored
  }
  return pts;
}

inline Pair read_pair(const std::string& prefix, int index) {
  const std::string p = prefix + "_" + std::to_string(index);
  Pair r;
  r.target = read_xyz(p + "_target.xyz");
  r.source = read_xyz(p + "_source.xyz");
  std::ifstream in(p + "_T_target_source.txt");
  for (int i = 0; i < 4; ++i)
    for (int k = 0; k < 4; ++k)
      if (!(in >> r.T_true(i, k))) {
        std::fprintf(stderr, "cannot read %s_T_target_source.txt\n", p.c_str());
        std::exit(2);
      }
  return r;
}

// Translation error (m) and rotation error (degrees, the angle of R_trueᵀ R) of T against truth.
inline void pose_error(const Eigen::Matrix4d& T, const Eigen::Matrix4d& truth, double& t_err, double& r_err_deg) {
  t_err = (T.topRightCorner<3, 1>() - truth.topRightCorner<3, 1>()).norm();
  const Eigen::Matrix3d dR = truth.topLeftCorner<3, 3>().transpose() * T.topLeftCorner<3, 3>();
  const double c = std::clamp(0.5 * (dR.trace() - 1.0), -1.0, 1.0);
  r_err_deg = std::acos(c) * 180.0 / 3.14159265358979323846;
}

// Process CPU time (all threads), milliseconds: the load-independent figure for a
// multi-threaded call on a shared machine.
inline double process_cpu_ms() {
  timespec ts{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
  return 1e3 * static_cast<double>(ts.tv_sec) + 1e-6 * static_cast<double>(ts.tv_nsec);
}

// One result line, tab-separated, the same columns on both sides (summarised by
// bench/peers/summarise_pairs.py).
inline void print_row(const char* impl, const std::string& label, int pair, const char* method, int threads, int run,
                      int iterations, double t_err, double r_err_deg, double wall_ms, double cpu_ms) {
  std::printf("row\t%s\t%s\t%d\t%s\t%d\t%d\t%d\t%.6f\t%.6f\t%.2f\t%.2f\n", impl, label.c_str(), pair, method, threads,
              run, iterations, t_err, r_err_deg, wall_ms, cpu_ms);
  std::fflush(stdout);
}

}  // namespace rescuemap::bench::pairs
