// rescuemap register SOURCE TARGET: pairwise ICP of two clouds in any supported
// format. Prints T_target_source (4x4, row-major) and the statistics; exit 0
// when ICP converged, 3 when it did not, 2 for bad input.

#include <chrono>
#include <filesystem>
#include <memory>
#include <string>
#include <system_error>
#include <vector>

#include <CLI/CLI.hpp>
#include <fmt/core.h>
#include <nlohmann/json.hpp>

#include "command.hpp"
#include "rescuemap/core/error.hpp"
#include "rescuemap/core/transform.hpp"
#include "rescuemap/icp/icp.hpp"
#include "rescuemap/icp/normals.hpp"
#include "rescuemap/io/atomic_file.hpp"
#include "rescuemap/io/cloud_io.hpp"
#include "rescuemap/io/io_error.hpp"
#include "rescuemap/io/pose_io.hpp"
#include "rescuemap/mapping/voxel_reduce.hpp"
#include "rescuemap/search/factory.hpp"

namespace rescuemap::app {

namespace {

namespace fs = std::filesystem;

struct RegisterOptions {
  std::string source, target;
  std::string init, init_target;
  std::string minimizer = "svd";
  std::string kernel = "none";
  std::string backend = "kdtree";
  std::vector<double> filter_range;  // empty, or {min, max} in m
  double voxel = 0.0;
  int normals_k = 10;
  int covariance_k = CovarianceParams{}.k;
  std::string output, report;
  bool trace = false;
  IcpParams icp;
};

int run_register(const RegisterOptions& o) {
  using Clock = std::chrono::steady_clock;
  IcpParams params = o.icp;
  params.minimizer = minimizer_from_name(o.minimizer);
  params.kernel = robust_kernel_from_name(o.kernel);
  params.trace = o.trace;
  params.validate();
  VoxelParams voxel;
  voxel.size = o.voxel;
  voxel.validate();
  NormalParams normal_params;
  normal_params.k = o.normals_k;
  normal_params.threads = params.threads;
  normal_params.validate();
  params.covariance.k = o.covariance_k;
  params.covariance.threads = params.threads;
  params.validate();

  ReadOptions ro;
  ro.drop_non_finite = true;
  if (!o.filter_range.empty()) {
    ro.min_range = o.filter_range[0];
    ro.max_range = o.filter_range[1];
    if (ro.min_range > ro.max_range)
      throw InvalidArgument(fmt::format("--filter-range: MIN = {} must not exceed MAX = {}", ro.min_range, ro.max_range));
  }
  ro.validate();
  const Transform T_init = [&] {
    Transform T = o.init.empty() ? Transform::Identity() : read_pose(o.init);
    if (!o.init_target.empty()) T = read_pose(o.init_target).inverse() * T;
    return T;
  }();
  const PointCloud source_cloud = read_cloud(o.source, ro);
  const PointCloud target_cloud = read_cloud(o.target, ro);
  if (source_cloud.empty()) throw InvalidArgument(o.source + ": no points left after filtering");
  if (target_cloud.empty()) throw InvalidArgument(o.target + ": no points left after filtering");

  const auto t0 = Clock::now();
  const PointCloud source = voxel_reduce(source_cloud, voxel);
  // Register in a local frame at the target's centroid (float precision far from the origin).
  Eigen::Vector3d origin = Eigen::Vector3d::Zero();
  for (const auto& p : target_cloud.points) origin += p.cast<double>();
  origin /= static_cast<double>(target_cloud.size());
  std::vector<Point3f> local(target_cloud.points);
  for (auto& p : local) p = (p.cast<double>() - origin).cast<float>();
  SearchParams sp;
  std::unique_ptr<NearestNeighborIndex> index = make_nn_index(o.backend, sp);
  index->build(local);
  std::vector<Point3f> normals;
  if (params.minimizer == MinimizerKind::kPointToPlane) {
    normal_params.viewpoint = -origin;  // the target's sensor sits at its frame origin
    normals = estimate_normals(local, *index, normal_params);
  }
  std::vector<Covariance3f> covariances;
  if (uses_covariances(params.minimizer)) covariances = estimate_covariances(local, *index, params.covariance);
  RegistrationTarget target;
  target.index = index.get();
  target.points = local;
  target.normals = normals;
  target.covariances = covariances;
  target.origin = origin;
  const auto t1 = Clock::now();
  const IcpResult r = icp(target, source.points, T_init, params);
  const auto t2 = Clock::now();
  const double prep_ms = std::chrono::duration<double, std::milli>(t1 - t0).count();
  const double icp_ms = std::chrono::duration<double, std::milli>(t2 - t1).count();

  const Eigen::Matrix4d M = r.T_target_source.matrix();
  fmt::print("T_target_source =\n");
  for (int i = 0; i < 4; ++i) fmt::print("  {:14.9f} {:14.9f} {:14.9f} {:14.9f}\n", M(i, 0), M(i, 1), M(i, 2), M(i, 3));
  fmt::print("converged    {} ({})\niterations   {}\nrmse         {:.6f} m\ninliers      {} of {} ({:.1f} %)\n",
             r.converged ? "yes" : "no", icp_stop_name(r.stop), r.iterations, r.rmse, r.inliers, source.size(), 100.0 * r.inlier_ratio);
  fmt::print("rotation     {:.4f} deg from the start, translation {:.4f} m from the start\n",
             rotation_angle(T_init.inverse() * r.T_target_source) * 180.0 / 3.14159265358979323846,
             (r.T_target_source.translation() - T_init.translation()).norm());
  fmt::print("time         {:.1f} ms (index + normals/covariances + voxel {:.1f} ms, ICP {:.1f} ms), {} thread(s), {}\n",
             prep_ms + icp_ms, prep_ms, icp_ms, params.threads, index->name());
  if (!r.failure.empty()) fmt::print("failure      {}\n", r.failure);

  if (!o.output.empty()) write_cloud(o.output, transformed(source_cloud, r.T_target_source));
  if (!o.report.empty()) {
    nlohmann::json j;
    std::vector<double> m16;
    for (int i = 0; i < 4; ++i)
      for (int k = 0; k < 4; ++k) m16.push_back(M(i, k));
    j["T_target_source"] = m16;
    j["converged"] = r.converged;
    j["stop"] = icp_stop_name(r.stop);
    j["iterations"] = r.iterations;
    j["rmse"] = r.rmse;
    j["inliers"] = r.inliers;
    j["inlier_ratio"] = r.inlier_ratio;
    j["source_points"] = source.size();
    j["target_points"] = target_cloud.size();
    j["time_ms"] = prep_ms + icp_ms;
    j["icp_ms"] = icp_ms;
    j["minimizer"] = minimizer_name(params.minimizer);
    j["backend"] = index->name();
    j["threads"] = params.threads;
    j["max_dist"] = params.max_dist;
    j["kernel"] = robust_kernel_name(params.kernel);
    j["failure"] = r.failure;
    if (o.trace) {
      nlohmann::json tr = nlohmann::json::array();
      for (const auto& it : r.trace)
        tr.push_back({{"iteration", it.iteration}, {"max_dist", it.max_dist}, {"pairs", it.pairs}, {"mse", it.mse},
                      {"kernel_scale", it.kernel_scale}});
      j["trace"] = tr;
    }
    write_file_atomic(o.report, j.dump(2) + "\n");
  }
  return r.converged ? kExitOk : kExitNotConverged;
}

}  // namespace

Action add_register_command(CLI::App& app) {
  auto o = std::make_shared<RegisterOptions>();
  app.description(
      "Register SOURCE onto TARGET with ICP and print T_target_source (maps source points into the target "
      "frame; 4x4, row-major). Exit 0 converged, 3 not converged, 2 bad input.");
  app.add_option("SOURCE", o->source, "Cloud to move (.3d .asc .ply .pcd .xyz .txt .bin)")->required();
  app.add_option("TARGET", o->target, "Cloud to register onto (any format above)")->required();
  app.add_option("--init", o->init,
                 "Initial T_target_source from a file: 4x4 or 3x4 row-major text, 'x y z roll pitch yaw' (m, rad), "
                 "or a 3DTK .pose/.frames (default: identity)");
  app.add_option("--init-target", o->init_target,
                 "The target's pose in the same world as --init (e.g. its 3DTK .pose): the start becomes "
                 "inverse(init-target) * init");
  app.add_option("--minimizer", o->minimizer, "svd | ortho | quat | dualquat | plane (point-to-plane, PCA normals) | gicp (Generalized-ICP) | vgicp (GICP against voxel distributions, Koide 2021)")
      ->capture_default_str();
  app.add_option("--max-dist", o->icp.max_dist, "Maximum correspondence distance of the first iteration (m)")
      ->capture_default_str();
  app.add_option("--max-iter", o->icp.max_iterations, "Maximum number of iterations")->capture_default_str();
  app.add_option("--relative-mse", o->icp.relative_mse,
                 "Stop when the mean squared error changes by less than this fraction of itself; 0 = off")
      ->capture_default_str();
  app.add_option("--rotation-eps", o->icp.rotation_eps,
                 "Stop when the last increment rotates less (rad) and translates less than --translation-eps; 0 = off")
      ->capture_default_str();
  app.add_option("--translation-eps", o->icp.translation_eps,
                 "Translation bound of the increment rule (m); 0 = rotation-eps times the source's RMS radius")
      ->capture_default_str();
  app.add_option("--epsilon", o->icp.epsilon,
                 "Also stop when the mean squared error changes by less than this (m^2, absolute); 0 = off")
      ->capture_default_str();
  app.add_option("--shrink", o->icp.shrink,
                 "Multiply the correspondence distance by this after every iteration, (0, 1]; 1 = fixed; "
                 "needs --min-dist > 0 when < 1")
      ->capture_default_str();
  app.add_option("--min-dist", o->icp.min_dist, "Lower bound of the shrinking correspondence distance (m)")
      ->capture_default_str();
  app.add_option("--kernel", o->kernel, "Robust weights (IRLS): none | huber | geman-mcclure")->capture_default_str();
  app.add_option("--kernel-scale", o->icp.kernel_scale, "Huber threshold / Geman-McClure scale (m); 0 = estimated every iteration (Huber 1.345, Geman-McClure 3.85 x 1.4826 x median residual)")
      ->capture_default_str();
  app.add_option("--voxel", o->voxel, "Voxel-grid downsampling of the source before ICP, cube edge (m); 0 = off")
      ->capture_default_str();
  app.add_option("--normals-k", o->normals_k, "Neighbours for the target normals (plane minimiser only)")
      ->capture_default_str();
  app.add_option("--vgicp-resolution", o->icp.vgicp_resolution,
                 "VGICP's cube edge (m); 0 = the median distance of the target's points to their covariance-k-th neighbour")
      ->capture_default_str();
  app.add_option("--covariance-k", o->covariance_k, "Neighbours for the per-point covariances (gicp, vgicp)")
      ->capture_default_str();
  app.add_option("--threads", o->icp.threads, "Threads for search, normals and reduction (results identical)")
      ->capture_default_str();
  app.add_option("--backend", o->backend, "Nearest-neighbour backend: " + [] {
    std::string s;
    for (const auto& n : nn_backend_names()) s += (s.empty() ? "" : " | ") + n;
    return s;
  }())->capture_default_str();
  app.add_option("--filter-range", o->filter_range, "Keep only points with MIN <= range <= MAX (m), both clouds")
      ->expected(2);
  app.add_option("--output", o->output, "Write the moved source cloud (format by extension)");
  app.add_option("--report", o->report,
                 "Write a JSON report: T_target_source (16 numbers, row-major), converged, iterations, rmse (m), "
                 "inlier_ratio, time_ms (registration only, no loading), ...");
  app.add_flag("--trace", o->trace, "Add the per-iteration distance, pairs and MSE to the report");
  return [o] { return run_register(*o); };
}

}  // namespace rescuemap::app
