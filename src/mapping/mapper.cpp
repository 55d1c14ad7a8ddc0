#include "rescuemap/mapping/mapper.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <optional>
#include <utility>

#include "rescuemap/core/error.hpp"
#include "rescuemap/icp/icp.hpp"
#include "rescuemap/icp/target_features.hpp"
#include "rescuemap/mapping/pose_graph.hpp"
#include "rescuemap/mapping/rejection.hpp"
#include "rescuemap/mapping/sparse_point_map.hpp"
#include "rescuemap/mapping/voxel_reduce.hpp"
#include "rescuemap/search/factory.hpp"
#include "rescuemap/search/incremental_index.hpp"

namespace rescuemap {

namespace {
// Dijkstra costs: an ICP edge is one hop, an odometry edge counts as several
// (it is the measurement registration exists to correct).
constexpr double kIcpEdgeCost = 1.0;
constexpr double kOdometryEdgeCost = 10.0;
// Relaxation weights: ICP edges from their point pairs (pose_graph.hpp, LUM-style);
// odometry as a weak prior, σ = 2° in rotation and 0.2 m in translation, so it only
// carries scans that no registration placed (rejected ones).
Eigen::Matrix<double, 6, 6> odometry_information() {
  Eigen::Matrix<double, 6, 1> d;
  const double sr = 2.0 * M_PI / 180.0, st = 0.2;
  d << 1 / (sr * sr), 1 / (sr * sr), 1 / (sr * sr), 1 / (st * st), 1 / (st * st), 1 / (st * st);
  return d.asDiagonal();
}

double ms_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
}
}  // namespace

struct Mapper::Impl {
  MapperParams params;
  ScanGraph graph;
  std::vector<std::vector<Point3f>> reduced;  // per scan, own frame (what ICP sees)
  std::vector<Transform> odom;
  std::vector<double> stamps;
  std::vector<ScanReport> reports;
  std::uint64_t pose_version = 0;
  bool finished = false;
  int passes = 0;
  int last_accepted = -1;
  RelaxSummary relax_summary;

  // The map: sparse (density-bounded) or every merged point; the metascan's
  // incremental index holds the same points for the ICP correspondence search.
  std::optional<SparsePointMap> sparse;
  std::vector<Point3f> dense;
  std::optional<IncrementalIndex> metascan;
  // metascan_backend != "incremental": a static index over the map's points (the
  // metascan is the map), rebuilt when a merge has made it stale.
  std::unique_ptr<NearestNeighborIndex> metascan_static;
  bool metascan_stale = true;
  bool use_incremental() const { return params.metascan_backend == "incremental"; }
  std::size_t metascan_size() const { return use_incremental() ? metascan->size() : map_points().size(); }
  // Pairwise: index over the last accepted scan (own frame).
  std::unique_ptr<NearestNeighborIndex> prev_index;
  int prev_index_scan = -1;

  explicit Impl(MapperParams p) : params(std::move(p)) {
    params.validate();
    params.icp.threads = params.threads;
    reset_map();
  }

  void reset_map() {
    dense.clear();
    sparse.reset();
    metascan.reset();
    metascan_static.reset();
    metascan_stale = true;
    if (params.sparse_map.enabled) sparse.emplace(params.sparse_map.min_dist);
    if (params.strategy == Strategy::kMetascan) {
      metascan.emplace();
      // Fail early on an unknown backend name (the factory lists the known ones).
      if (!use_incremental()) metascan_static = make_nn_index(params.metascan_backend, SearchParams{});
    }
  }

  std::span<const Point3f> map_points() const {
    if (sparse) return sparse->points();
    return dense;
  }

  // Adds scan i (reduced points, moved to the map) to the map and the metascan index.
  void merge(int i, const Transform& T_map_scan) {
    std::vector<Point3f> moved = reduced[static_cast<std::size_t>(i)];
    transform_in_place(T_map_scan, moved);
    std::span<const Point3f> added;
    if (sparse) {
      const SparseInsertResult r = sparse->insert(moved, params.threads);
      added = sparse->points().subspan(r.first_index, r.added);
    } else {
      const std::size_t first = dense.size();
      dense.insert(dense.end(), moved.begin(), moved.end());
      added = std::span<const Point3f>(dense).subspan(first);
    }
    if (metascan && !added.empty()) {
      if (use_incremental()) {
        metascan->add(added);
      } else {
        metascan_stale = true;
      }
    }
  }

  const NearestNeighborIndex& index_over_scan(int j) {
    if (prev_index_scan != j || !prev_index) {
      prev_index = make_nn_index(params.search_backend, SearchParams{});
      prev_index->build(reduced[static_cast<std::size_t>(j)]);
      prev_index_scan = j;
    }
    return *prev_index;
  }

  // Registers reduced scan i against scan j (own frames) from T_j_i guess.
  IcpResult register_pair(int i, int j, const Transform& T_j_i_guess) {
    const NearestNeighborIndex& index = index_over_scan(j);
    RegistrationTarget target;
    target.index = &index;
    target.points = reduced[static_cast<std::size_t>(j)];
    const TargetFeatures features = target_features(target.points, index, params.icp);  // normals / covariances
    features.attach(target);
    return icp(target, reduced[static_cast<std::size_t>(i)], T_j_i_guess, params.icp);
  }

  IcpResult register_metascan(int i, const Transform& T_map_guess) {
    RegistrationTarget target;
    if (use_incremental()) {
      target.index = &*metascan;
      target.points = metascan->points();
    } else {
      if (metascan_stale) {
        metascan_static->build(map_points());
        metascan_stale = false;
      }
      target.index = metascan_static.get();
      target.points = map_points();
    }
    const TargetFeatures features = target_features(target.points, *target.index, params.icp);
    features.attach(target);
    return icp(target, reduced[static_cast<std::size_t>(i)], T_map_guess, params.icp);
  }

  const ScanReport& add_scan(ScanInput scan) {
    const auto t0 = std::chrono::steady_clock::now();
    scan.cloud.check_consistent();
    if (!scan.T_odom_scan.matrix().allFinite()) throw InvalidArgument("add_scan: T_odom_scan is not finite");
    if (finished) throw std::logic_error("Mapper::add_scan after finish()");
    const int i = static_cast<int>(reports.size());
    ScanReport rep;
    rep.index = i;
    rep.points = scan.cloud.size();
    rep.stamp = scan.stamp;
    {
      PointCloud r = voxel_reduce(scan.cloud, params.voxel);
      std::vector<Point3f> finite;
      finite.reserve(r.size());
      for (const Point3f& p : r.points)
        if (p.allFinite()) finite.push_back(p);
      reduced.push_back(std::move(finite));
    }
    rep.reduced_points = reduced.back().size();
    rep.reduce_ms = ms_since(t0);
    const auto t_reg = std::chrono::steady_clock::now();
    odom.push_back(scan.T_odom_scan);
    stamps.push_back(scan.stamp);

    Transform T = scan.T_odom_scan;
    std::optional<std::string> reject;
    std::optional<IcpResult> res;
    int icp_partner = -1;
    if (i > 0) {
      // The odometry step is checked from the previous scan. When that scan was
      // itself rejected (an odometry glitch), a plausible step from the last
      // accepted scan clears this one, and the guess is taken from there.
      int ref = i - 1;
      reject = check_odometry_jump(odom[static_cast<std::size_t>(ref)], scan.T_odom_scan, params.rejection);
      if (reject && last_accepted >= 0 && last_accepted != ref &&
          !check_odometry_jump(odom[static_cast<std::size_t>(last_accepted)], scan.T_odom_scan, params.rejection)) {
        reject.reset();
        ref = last_accepted;
      }
      // 3DTK's initial guess: the odometry step on top of the last registered pose.
      const Transform guess =
          graph.node(ref).T_map_scan * odom[static_cast<std::size_t>(ref)].inverse() * scan.T_odom_scan;
      T = guess;
      if (!reject && params.strategy != Strategy::kOdometry) {
        if (rep.reduced_points < static_cast<std::size_t>(params.min_points)) {
          reject = "too few points (" + std::to_string(rep.reduced_points) + " < " +
                   std::to_string(params.min_points) + ")";
        } else if (params.strategy == Strategy::kMetascan) {
          if (metascan_size() == 0) {
            reject = std::string("empty metascan (no earlier scan was merged)");
          } else {
            res = register_metascan(i, guess);
            icp_partner = last_accepted;
          }
        } else {
          icp_partner = last_accepted >= 0 ? last_accepted : i - 1;
          const Transform T_map_j = graph.node(icp_partner).T_map_scan;
          res = register_pair(i, icp_partner, T_map_j.inverse() * guess);
          res->T_target_source = T_map_j * res->T_target_source;  // now T_map_i
        }
        if (res) {
          rep.iterations = res->iterations;
          rep.rmse = res->rmse;
          rep.inlier_ratio = res->inlier_ratio;
          rep.converged = res->converged;
          // The share first: a scan that found (almost) no pairs also makes the minimiser give up,
          // and "too few correspondences" is the more useful reason.
          if (auto r = check_inlier_ratio(res->inlier_ratio, params.rejection)) reject = r;
          else if (!res->failure.empty()) reject = "registration failed: " + res->failure;
          else if (!res->T_target_source.matrix().allFinite()) reject = std::string("registration gave a non-finite pose");
          if (!reject) T = res->T_target_source;
        }
      }
    }
    rep.register_ms = ms_since(t_reg);
    graph.add_node(std::move(scan.cloud), T);
    if (i > 0)
      graph.add_edge(i - 1, i, EdgeType::kOdometry, odom[static_cast<std::size_t>(i - 1)].inverse() * odom.back(),
                     kOdometryEdgeCost, odometry_information());
    if (res && !reject && icp_partner >= 0) {
      const EdgeType type = params.strategy == Strategy::kMetascan ? EdgeType::kMetascanIcp : EdgeType::kPairwiseIcp;
      graph.add_edge(icp_partner, i, type, graph.node(icp_partner).T_map_scan.inverse() * T, kIcpEdgeCost,
                     icp_information(reduced.back(), res->rmse, res->inlier_ratio));
    }
    rep.accepted = !reject.has_value();
    if (reject) rep.reason = *reject;
    rep.T_map_scan = T;
    if (rep.accepted) {
      const auto t_merge = std::chrono::steady_clock::now();
      merge(i, T);
      rep.merge_ms = ms_since(t_merge);
      last_accepted = i;
    }
    rep.time_ms = ms_since(t0);
    reports.push_back(std::move(rep));
    return reports.back();
  }

  // "Paarweise Registrierung II": register every accepted scan against its
  // chain predecessor again, from the current poses, until a whole pass moves no
  // pose by more than the tolerance.
  void iterate_chain() {
    const int n = static_cast<int>(reports.size());
    const IterateParams& it = params.iterate;
    for (passes = 0; passes < it.max_passes;) {
      ++passes;
      bool moved = false;
      int prev = -1;
      std::vector<Transform> before(static_cast<std::size_t>(n));
      for (int i = 0; i < n; ++i) before[static_cast<std::size_t>(i)] = graph.node(i).T_map_scan;
      for (int i = 0; i < n; ++i) {
        ScanReport& rep = reports[static_cast<std::size_t>(i)];
        if (i > 0 && !rep.accepted) {
          // A rejected scan keeps riding on odometry from its predecessor's current pose.
          const Transform T = graph.node(i - 1).T_map_scan * odom[static_cast<std::size_t>(i - 1)].inverse() *
                              odom[static_cast<std::size_t>(i)];
          graph.set_pose(i, T);
          continue;
        }
        if (i == 0) {  // the first scan anchors the map frame
          prev = 0;
          continue;
        }
        const Transform T_map_j = graph.node(prev).T_map_scan;
        const Transform T_map_i_old = before[static_cast<std::size_t>(i)];
        // Start from the relative pose the last pass found (it carries the registration).
        const Transform T_j_i_guess = before[static_cast<std::size_t>(prev)].inverse() * T_map_i_old;
        IcpResult r = register_pair(i, prev, T_j_i_guess);
        Transform T = T_map_j * T_j_i_guess;
        if (r.failure.empty() && r.T_target_source.matrix().allFinite()) {
          T = T_map_j * r.T_target_source;
          rep.iterations = r.iterations;
          rep.rmse = r.rmse;
          rep.inlier_ratio = r.inlier_ratio;
          rep.converged = r.converged;
        }
        graph.set_pose(i, T);
        prev = i;
      }
      for (int i = 0; i < n; ++i) {
        const Transform d = before[static_cast<std::size_t>(i)].inverse() * graph.node(i).T_map_scan;
        if (translation_norm(d) > it.tolerance_m || rotation_angle(d) * 180.0 / M_PI > it.tolerance_deg) moved = true;
      }
      if (!moved) break;
    }
  }

  // Loop closing (RelaxMapperParams): for every accepted scan j, the nearest earlier
  // accepted scans i (j − i >= loop_min_gap, scanner distance <= loop_closure_dist)
  // are registered pairwise from the current relative pose; a registration with
  // enough correspondences becomes a kLoopClosure edge.
  void close_loops() {
    const RelaxMapperParams& rp = params.relax;
    if (rp.loop_closure_dist <= 0.0) return;
    const int n = static_cast<int>(reports.size());
    for (int j = 0; j < n; ++j) {
      if (!reports[static_cast<std::size_t>(j)].accepted) continue;
      const Transform T_map_j = graph.node(j).T_map_scan;
      std::vector<std::pair<double, int>> cand;
      for (int i = 0; i + rp.loop_min_gap <= j; ++i) {
        if (!reports[static_cast<std::size_t>(i)].accepted) continue;
        const double d = (graph.node(i).T_map_scan.translation() - T_map_j.translation()).norm();
        if (d <= rp.loop_closure_dist) cand.emplace_back(d, i);
      }
      std::sort(cand.begin(), cand.end());
      if (cand.size() > static_cast<std::size_t>(rp.loop_max_per_scan))
        cand.resize(static_cast<std::size_t>(rp.loop_max_per_scan));
      for (const auto& [d, i] : cand) {
        ++relax_summary.loop_candidates;
        const Transform guess = graph.node(i).T_map_scan.inverse() * T_map_j;
        const IcpResult r = register_pair(j, i, guess);
        if (!r.failure.empty() || !r.T_target_source.matrix().allFinite() ||
            r.inlier_ratio < rp.loop_min_inlier_ratio)
          continue;
        graph.add_edge(i, j, EdgeType::kLoopClosure, r.T_target_source, kIcpEdgeCost,
                       icp_information(reduced[static_cast<std::size_t>(j)], r.rmse, r.inlier_ratio));
        ++relax_summary.loop_edges;
      }
    }
  }

  void relax() {
    const auto t0 = std::chrono::steady_clock::now();
    close_loops();
    RelaxParams rp;
    rp.max_iterations = params.relax.max_iterations;
    rp.fixed = 0;  // the first scan defines the map frame
    rp.edge_scale.assign(graph.num_edges(), 1.0);
    RelaxResult r = relax_pose_graph(graph, rp);
    relax_summary.initial_error = r.initial_error;
    // Outlier edges: an ICP result caught in a wrong minimum is as stiff as a good one,
    // so the optimum would bend every pose towards it. After each round, registration
    // edges that the relaxed poses contradict by more than the bounds are switched off
    // and the graph is relaxed again (a hard version of switchable constraints,
    // Sünderhauf & Protzel 2012). Odometry edges are weak already and stay.
    for (int round = 0; round < 3; ++round) {
      int dropped = 0;
      for (std::size_t k = 0; k < graph.num_edges(); ++k) {
        const ScanEdge& e = graph.edges()[k];
        if (e.type == EdgeType::kOdometry || rp.edge_scale[k] == 0.0) continue;
        const Transform d = e.T_to_from * r.poses[static_cast<std::size_t>(e.from)].inverse() *
                            r.poses[static_cast<std::size_t>(e.to)];
        if (translation_norm(d) > params.relax.outlier_m ||
            rotation_angle(d) * 180.0 / M_PI > params.relax.outlier_deg) {
          rp.edge_scale[k] = 0.0;
          ++dropped;
        }
      }
      if (dropped == 0) break;
      relax_summary.outlier_edges += dropped;
      r = relax_pose_graph(graph, rp);
    }
    for (std::size_t i = 0; i < r.poses.size(); ++i) graph.set_pose(static_cast<int>(i), r.poses[i]);
    relax_summary.ran = true;
    relax_summary.iterations = r.iterations;
    relax_summary.converged = r.converged;
    relax_summary.final_error = r.final_error;
    relax_summary.time_ms = ms_since(t0);
  }

  void finish() {
    if (finished) return;
    finished = true;
    const bool iterate = params.strategy == Strategy::kPairwiseIterated;
    if ((!iterate && !params.relax.enabled) || reports.size() < 2) return;
    std::vector<Transform> old;
    for (std::size_t i = 0; i < reports.size(); ++i) old.push_back(graph.node(static_cast<int>(i)).T_map_scan);
    if (iterate) iterate_chain();
    if (params.relax.enabled) relax();
    bool changed = false;
    for (std::size_t i = 0; i < reports.size(); ++i)
      changed = changed || !(graph.node(static_cast<int>(i)).T_map_scan.matrix() == old[i].matrix());
    if (!changed) return;
    ++pose_version;
    // Rebuild the map from the refined poses.
    reset_map();
    for (std::size_t i = 0; i < reports.size(); ++i)
      if (reports[i].accepted) merge(static_cast<int>(i), graph.node(static_cast<int>(i)).T_map_scan);
  }
};

Mapper::Mapper(MapperParams params) : impl_(std::make_unique<Impl>(std::move(params))) {}
Mapper::~Mapper() = default;
Mapper::Mapper(Mapper&&) noexcept = default;
Mapper& Mapper::operator=(Mapper&&) noexcept = default;

const ScanReport& Mapper::add_scan(ScanInput scan) { return impl_->add_scan(std::move(scan)); }
void Mapper::finish() { impl_->finish(); }
std::size_t Mapper::num_scans() const { return impl_->reports.size(); }
const std::vector<ScanReport>& Mapper::reports() const { return impl_->reports; }
Transform Mapper::pose(int index) const { return impl_->graph.node(index).T_map_scan; }
const PointCloud& Mapper::scan_cloud(int index) const { return impl_->graph.node(index).cloud; }
std::span<const Point3f> Mapper::map_points() const { return impl_->map_points(); }
std::uint64_t Mapper::pose_version() const { return impl_->pose_version; }
const ScanGraph& Mapper::graph() const { return impl_->graph; }
const MapperParams& Mapper::params() const { return impl_->params; }
double Mapper::stamp(int index) const {
  impl_->graph.node(index);  // range check
  return impl_->stamps[static_cast<std::size_t>(index)];
}
const Transform& Mapper::odometry(int index) const {
  impl_->graph.node(index);
  return impl_->odom[static_cast<std::size_t>(index)];
}
int Mapper::passes() const { return impl_->passes; }
const RelaxSummary& Mapper::relax_summary() const { return impl_->relax_summary; }

}  // namespace rescuemap
