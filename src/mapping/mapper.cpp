#include "rescuemap/mapping/mapper.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <future>
#include <iterator>
#include <optional>
#include <utility>

#include "rescuemap/core/error.hpp"
#include "rescuemap/core/units.hpp"
#include "rescuemap/core/rotation.hpp"
#include "rescuemap/mapping/adaptive.hpp"
#include "detail/registration_strategy.hpp"
#include "rescuemap/mapping/elch.hpp"
#include "rescuemap/icp/icp.hpp"
#include "rescuemap/mapping/pose_graph.hpp"
#include "rescuemap/mapping/rejection.hpp"
#include "rescuemap/icp/covariances.hpp"
#include "rescuemap/icp/voxel_gaussians.hpp"
#include "rescuemap/search/kdtree.hpp"
#include "rescuemap/mapping/map_store.hpp"
#include "rescuemap/mapping/voxel_reduce.hpp"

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
  // Per scan, own frame: GICP's covariances of the reduced points, estimated once per scan
  // (source of its registrations, and what the map keeps of its merged points); empty
  // unless the minimiser is GICP.
  std::vector<std::vector<Covariance3f>> covariances;
  std::vector<Transform> odom;
  std::vector<double> stamps;
  std::vector<ScanReport> reports;
  std::uint64_t pose_version = 0;
  bool finished = false;
  int passes = 0;
  int last_accepted = -1;
  // The last scan, when it was rejected for its correspondence share alone (its
  // registration ran to a finite pose): the bridge's anchor (RejectionParams::bridge).
  struct Shortfall {
    int index = -1;
    Transform T_map_scan;  // its best registration result
    double share = 0.0;
  };
  std::optional<Shortfall> shortfall;
  RelaxSummary relax_summary;
  std::vector<char> accepted;        // per scan: merged into the map
  std::optional<LoopCloser> loop;    // online loop closing (metascan, pairwise)
  int closures = 0;
  int loop_edges_unrelaxed = 0;      // loop edges added since the graph was last optimised
  bool map_moved = false;            // a closure moved the map's points (no density test since)
  // Per-edge factor for the relaxations (0 = switched off as an outlier), one per graph edge.
  std::vector<double> edge_scale;
  // Loop edges a link of the current relaxation round stands in for (relax(): LUM re-registers them).
  std::vector<std::size_t> replaced_loop_edges;
  // The loop events published so far: a copy of the loop closer's, taken in the mapper's
  // thread whenever no detection runs (so loop_events() never reads a list being written).
  std::vector<LoopEvent> events;

  // The strategy (odometry, pairwise, pairwise-iterated, metascan: detail/registration_strategy.hpp)
  // and the map it builds (map_store.hpp: points, index, cached target features).
  std::unique_ptr<mapping_detail::RegistrationStrategy> strategy;
  std::optional<MapStore> map;
  mapping_detail::StrategyContext context() { return {reduced, covariances, graph, *map, params}; }
  bool gicp() const { return uses_covariances(params.icp.minimizer); }  // GICP or VGICP
  double vgicp_resolution = 0.0;  // m, VGICP's cube edge (resolved from the first scan when derived)

  // The data-adaptive rules (adaptive.hpp). icp_run is params.icp with the
  // correspondence distance of the next registration filled in; voxel and sparse_min_dist
  // are the sizes in use (resolved from the first scan when derived).
  bool adaptive_dist = false;
  bool derive_voxel = false;
  AdaptiveThreshold threshold;
  IcpParams icp_run;
  VoxelParams voxel;
  double sparse_min_dist = 0.0;
  std::vector<double> ranges;  // per scan: the reduced scan's range quantile (m)

  // A loop detection for scan j running beside the mapper (LoopClosureParams::async): its
  // snapshot of the run (poses, acceptance, views of the reduced scans, the registration
  // settings) and its result. `detect_done` is declared last, so that destroying the
  // Impl waits for the detection before anything it reads goes.
  struct Detection {
    int j = -1;
    std::vector<Transform> poses;
    std::vector<char> accepted;
    std::vector<std::span<const Point3f>> reduced;
    IcpParams registration;
    std::vector<LoopEdge> edges;
    bool correct = false;
    double ms = 0.0;
    // For a correction (step 5), computed beside the mapper too: the graph without the
    // scans' points and its edges' scales at the snapshot, the detection's edges appended
    // when they close a loop; the corrected poses of its nodes and the time it took.
    ScanGraph graph;
    std::vector<double> edge_scale;
    std::vector<Transform> corrected;
    double correct_ms = 0.0;
  };
  std::unique_ptr<Detection> detection;

  explicit Impl(MapperParams p) : params(std::move(p)) {
    params.validate();
    params.icp.threads = params.threads;
    adaptive_dist = params.icp.max_dist == 0.0;
    derive_voxel = params.voxel.size == 0.0 && params.adaptive.voxel;
    icp_run = params.icp;
    if (adaptive_dist) icp_run.max_dist = std::max(params.adaptive.initial_max_dist, params.icp.min_dist);
    voxel = params.voxel;
    sparse_min_dist = params.sparse_map.min_dist;
    threshold = AdaptiveThreshold(params.adaptive, voxel.size);
    strategy = mapping_detail::make_strategy(params);
    reset_map();
    if (params.loop.enabled && strategy->closes_loops()) loop.emplace(params.loop, icp_run, params.search);
  }

  // The correspondence distance of the next registration (adaptive.hpp): from the
  // threshold's 3σ, shrinking to its lower bound when no schedule of the user's is set.
  void set_adaptive_distance() {
    const double start = std::max(threshold.max_dist(), params.icp.min_dist);
    icp_run.max_dist = start;
    const double floor = std::max(threshold.lower_bound(), params.icp.min_dist);
    if (params.icp.shrink == 1.0 && params.adaptive.shrink_iterations > 0 && floor > 0.0 && start > floor) {
      icp_run.min_dist = floor;
      icp_run.shrink = std::pow(floor / start, 1.0 / params.adaptive.shrink_iterations);
    }
  }

  // The first scan fixes a derived voxel size (and the sparse map's d_min with it), and
  // the scale of the adaptive distance's floor: the voxel edge, or where no voxel reduces
  // the scans (the first has no more than voxel_points points, or no reduction is set),
  // the first scan's point spacing (median_point_spacing).
  void resolve_voxel(const PointCloud& first) {
    if (!derive_voxel && !(adaptive_dist && voxel.size == 0.0)) return;
    if (derive_voxel) voxel.size = voxel_size_for_points(first, params.adaptive.voxel_points);
    const double scale = voxel.size > 0.0 ? voxel.size : median_point_spacing(first.points);
    if (derive_voxel && params.sparse_map.enabled)
      sparse_min_dist = std::clamp(std::max(params.sparse_map.min_dist, params.adaptive.sparse_fraction * scale),
                                   1e-4, 10.0);
    threshold = AdaptiveThreshold(params.adaptive, scale);
    reset_map();  // empty still; the sparse map takes the new d_min
  }

  std::vector<Transform> current_poses() const {
    std::vector<Transform> p;
    p.reserve(graph.num_nodes());
    for (std::size_t i = 0; i < graph.num_nodes(); ++i) p.push_back(graph.node(static_cast<int>(i)).T_map_scan);
    return p;
  }

  // From the current poses; `accepted` (not `reports`) so that a closure inside
  // add_scan includes the scan being added.
  void rebuild_map() {
    reset_map();
    map_moved = false;
    for (std::size_t i = 0; i < accepted.size(); ++i)
      if (accepted[i]) merge(static_cast<int>(i), graph.node(static_cast<int>(i)).T_map_scan);
  }

  // Relaxes the pose graph from the current poses (pose_graph.hpp) and writes the
  // poses back. Outliers: an ICP result caught in a wrong minimum is as stiff as a
  // good one, so the optimum would bend every pose towards it. After each round,
  // edges of the given types that the relaxed poses contradict by more than the
  // bounds are switched off and the graph is relaxed again (a hard version of
  // switchable constraints, Sünderhauf & Protzel 2012). Odometry edges are weak
  // already and stay.
  RelaxResult optimise(const std::vector<EdgeType>& may_switch_off, int* dropped_total) {
    edge_scale.resize(graph.num_edges(), 1.0);
    RelaxResult r = optimise_graph(graph, edge_scale, may_switch_off, dropped_total, params, icp_run);
    for (std::size_t i = 0; i < r.poses.size(); ++i) graph.set_pose(static_cast<int>(i), r.poses[i]);
    return r;
  }
  // The same on any graph g (the mapper's, or a closure's copy) with one scale per edge
  // (updated in place); `icp` gives the outlier bound's scale. Writes no pose back.
  static RelaxResult optimise_graph(const ScanGraph& g, std::vector<double>& scale,
                                    const std::vector<EdgeType>& may_switch_off, int* dropped_total,
                                    const MapperParams& params, const IcpParams& icp) {
    RelaxParams rp;
    rp.max_iterations = params.relax.max_iterations;
    rp.fixed = 0;  // the first scan defines the map frame
    rp.edge_scale = scale;
    RelaxResult r = relax_pose_graph(g, rp);
    const double initial = r.initial_error;
    const double outlier_m = relax_outlier_bound(params.relax, icp);
    for (int round = 0; round < 3; ++round) {
      int dropped = 0;
      for (std::size_t k = 0; k < g.num_edges(); ++k) {
        const ScanEdge& e = g.edges()[k];
        if (rp.edge_scale[k] == 0.0 ||
            std::find(may_switch_off.begin(), may_switch_off.end(), e.type) == may_switch_off.end())
          continue;
        const Transform d = e.T_to_from * r.poses[static_cast<std::size_t>(e.from)].inverse() *
                            r.poses[static_cast<std::size_t>(e.to)];
        if (translation_norm(d) > outlier_m || rotation_angle(d) / kDeg > params.relax.outlier_deg) {
          rp.edge_scale[k] = 0.0;
          ++dropped;
        }
      }
      if (dropped == 0) break;
      if (dropped_total) *dropped_total += dropped;
      r = relax_pose_graph(g, rp);
    }
    r.initial_error = initial;
    scale = rp.edge_scale;
    return r;
  }

  // Step 5 of a closure (docs/mapping.md), computed on a pose-only copy g of the graph
  // that already holds the closing edges; e (scan e.j, the newest, belongs at
  // T_map_i · T_i_j) is the newest of them. The error is distributed over the scans of the
  // loop first (ELCH, elch.hpp), so the relaxation starts inside its basin; then the whole
  // graph is relaxed, and loop edges the relaxed poses still contradict are switched off
  // in `scale` (a wrong match can pass the pairwise consistency check in a symmetric
  // place). Returns g's corrected poses. It reads nothing of the mapper's but its
  // parameters, so it runs beside the next scan with the detection (start_detection);
  // applying the result (apply_correction) is the mapper thread's part.
  static std::vector<Transform> corrected_poses(ScanGraph& g, std::vector<double>& scale, const LoopEdge& e,
                                                const MapperParams& params, const IcpParams& icp) {
    std::vector<Transform> poses;
    poses.reserve(g.num_nodes());
    for (std::size_t k = 0; k < g.num_nodes(); ++k) poses.push_back(g.node(static_cast<int>(k)).T_map_scan);
    std::vector<int> seq;
    std::vector<double> weights;
    for (int k = e.i; k <= e.j; ++k) {
      seq.push_back(k);
      double w = 0.0;
      if (k > e.i) {
        const Transform step = poses[static_cast<std::size_t>(k - 1)].inverse() * poses[static_cast<std::size_t>(k)];
        w = std::max(step_covariance(step, params.loop.drift).trace(), 1e-12);
      }
      weights.push_back(w);
    }
    std::vector<int> after;
    for (int k = e.j + 1; k < static_cast<int>(poses.size()); ++k) after.push_back(k);
    distribute_loop_error(poses, seq, weights, poses[static_cast<std::size_t>(e.i)] * e.T_i_j, after);
    for (std::size_t k = 0; k < poses.size(); ++k) g.set_pose(static_cast<int>(k), poses[k]);
    scale.resize(g.num_edges(), 1.0);
    return optimise_graph(g, scale, {EdgeType::kLoopClosure}, nullptr, params, icp).poses;
  }

  // Applies a detection's correction to the run as it is now: the graph's poses, the
  // edges' scales (`loop_edges`: where the detection's edges landed in the graph), the
  // loop closer's state, and the map's points, each moved with the scan it came from
  // (MapStore::move_points: O(points), instead of re-merging every scan, whose density
  // tests were most of a closure's time on a long run; finish() rebuilds the map from
  // scratch once at the end). A scan added after the detection's snapshot (the one
  // registered beside it) moves with the snapshot's newest scan: it was registered
  // against the uncorrected map around that one.
  void apply_correction(const Detection& d, const std::vector<std::size_t>& loop_edges) {
    const std::size_t n0 = d.poses.size();  // the snapshot's (d.graph holds the ELCH poses now)
    const std::vector<Transform> before = current_poses();
    std::vector<Transform> correction(before.size());
    for (std::size_t k = 0; k < before.size(); ++k) {
      const int node = static_cast<int>(k);
      if (k < n0 && before[k].matrix() == d.poses[k].matrix()) {
        graph.set_pose(node, d.corrected[k]);  // exact where the pose is the snapshot's
      } else {
        // Added since the snapshot, or re-placed since (a bridge): the correction of its
        // snapshot pose (or of the snapshot's last one) applied to the pose it has now.
        const std::size_t from = std::min(k, n0 - 1);
        graph.set_pose(node, d.corrected[from] * d.poses[from].inverse() * before[k]);
      }
      correction[k] = graph.node(node).T_map_scan * before[k].inverse();
    }
    const std::size_t e0 = d.graph.num_edges() - d.edges.size();  // the snapshot's own edges
    edge_scale.resize(graph.num_edges(), 1.0);
    for (std::size_t k = 0; k < e0; ++k) edge_scale[k] = d.edge_scale[k];
    for (std::size_t t = 0; t < loop_edges.size(); ++t) edge_scale[loop_edges[t]] = d.edge_scale[e0 + t];
    loop_edges_unrelaxed = 0;
    ++pose_version;
    ++closures;
    loop->loop_closed(d.edges.back().i, d.edges.back().j);
    map->move_points(correction);
    map_moved = true;
  }

  void reset_map() {
    MapStoreParams mp;
    mp.sparse = params.sparse_map.enabled;
    mp.sparse_min_dist = sparse_min_dist;
    mp.indexed = strategy->needs_map_index();
    mp.backend = params.metascan_backend;
    mp.search = params.search;
    mp.threads = params.threads;
    mp.covariances = gicp() && mp.indexed;
    if (mp.covariances && params.icp.minimizer == MinimizerKind::kVgicp) mp.vgicp_resolution = vgicp_resolution;
    // A rebuild (loop closure) empties the store and keeps its index object; a new
    // store only when the settings changed (the derived voxel's d_min).
    if (map && map->params() == mp)
      map->clear();
    else
      map.emplace(mp);
  }

  std::span<const Point3f> map_points() const { return map->points(); }

  // Adds scan i (reduced points, moved to the map) to the map and its index.
  void merge(int i, const Transform& T_map_scan) {
    std::vector<Point3f> moved = reduced[static_cast<std::size_t>(i)];
    transform_in_place(T_map_scan, moved);
    if (!map->params().covariances) {
      map->merge(moved, i);
      return;
    }
    const Eigen::Matrix3f R = T_map_scan.linear().cast<float>();
    std::vector<Covariance3f> turned = covariances[static_cast<std::size_t>(i)];
    for (Covariance3f& c : turned) c = rotate_covariance(R, c);
    map->merge(moved, i, turned);
  }

  static bool usable(const IcpResult& r) { return r.failure.empty() && r.T_target_source.matrix().allFinite(); }
  IcpResult register_scan(int i, int partner, const Transform& guess) {
    return strategy->register_scan(context(), i, partner, guess, icp_run);
  }
  // The same, counting the metascan crop's fallbacks (whole-map registrations) into rep.
  IcpResult register_scan(int i, int partner, const Transform& guess, ScanReport& rep) {
    const std::size_t fallbacks = strategy->crop_fallbacks();
    IcpResult r = register_scan(i, partner, guess);
    rep.crop_fallbacks += static_cast<int>(strategy->crop_fallbacks() - fallbacks);
    return r;
  }
  IcpResult register_pair(int i, int j, const Transform& T_j_i_guess, const IcpParams& icp) {
    return strategy->register_pair(context(), i, j, T_j_i_guess, icp);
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
    if (i == 0) resolve_voxel(scan.cloud);
    {
      PointCloud r = voxel_reduce(scan.cloud, voxel);
      std::vector<Point3f> finite;
      finite.reserve(r.size());
      for (const Point3f& p : r.points)
        if (p.allFinite()) finite.push_back(p);
      reduced.push_back(std::move(finite));
    }
    rep.reduced_points = reduced.back().size();
    if (gicp()) {
      CovarianceParams cp = params.icp.covariance;
      cp.threads = params.threads;
      covariances.push_back(estimate_covariances(reduced.back(), cp));
      // VGICP's cube edge: the profile's, or the covariances' neighbourhood scale on the
      // first scan (vgicp_resolution); the map store keeps its cubes from then on.
      if (i == 0 && params.icp.minimizer == MinimizerKind::kVgicp && reduced.back().size() >= 2) {
        KdTree tree;
        if (params.icp.vgicp_resolution <= 0.0) tree.build(reduced.back());
        vgicp_resolution = rescuemap::vgicp_resolution(params.icp, reduced.back(), tree);
        reset_map();
      }
    }
    ranges.push_back(range_quantile(reduced.back(), params.adaptive.range_quantile));
    rep.voxel_size = voxel.size;
    if (adaptive_dist) set_adaptive_distance();
    rep.max_dist = icp_run.max_dist;
    rep.reduce_ms = ms_since(t0);
    const auto t_reg = std::chrono::steady_clock::now();
    odom.push_back(scan.T_odom_scan);
    stamps.push_back(scan.stamp);

    Transform T = scan.T_odom_scan;
    std::optional<std::string> reject;
    std::optional<IcpResult> res;
    int icp_partner = -1;
    int bridged_from = -1;     // the rejected scan the bridge placed this one from
    double bridge_tried = -1;  // the best share of the bridge's pair registrations (-1: not tried)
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
      // An odometry jump alone does not reject a scan: the robot may have turned on the
      // spot. The scan is registered from the odometry guess and from yaw hypotheses
      // about its own z axis; the best of them must pass the overlap test.
      const std::optional<std::string> jump = reject;
      if (jump && strategy->registers()) reject.reset();
      rep.start = "odometry";
      if (!reject && strategy->registers()) {
        if (rep.reduced_points < static_cast<std::size_t>(params.min_points)) {
          reject = "too few points (" + std::to_string(rep.reduced_points) + " < " +
                   std::to_string(params.min_points) + ")";
        } else if (auto why = strategy->unavailable(context())) {
          reject = *why;
        } else {
          icp_partner = strategy->partner(i, last_accepted);
          // Yaw hypotheses (deg) about the scan's own z axis after a jump: every one is
          // registered and the one with the largest correspondence share wins (a wrong
          // minimum can still pass the share bound, so the first that passes is not enough).
          static constexpr double kYaw[] = {0.0, 20.0, -20.0, 40.0, -40.0, 60.0, -60.0};
          const int tries = jump ? static_cast<int>(std::size(kYaw)) : 1;
          double best_share = -1.0;
          for (int h = 0; h < tries; ++h) {
            const Transform g =
                guess * make_transform(rotation_from_rotation_vector(Eigen::Vector3d(0, 0, kYaw[h] * kDeg)),
                                       Eigen::Vector3d::Zero());
            IcpResult r = register_scan(i, icp_partner, g, rep);
            if (!res || (usable(r) && r.inlier_ratio > best_share)) {
              rep.target_points = strategy->last_target_points();
              best_share = usable(r) ? r.inlier_ratio : -1.0;
              res = std::move(r);
              if (jump) rep.start = "yaw " + std::to_string(static_cast<int>(kYaw[h])) + " deg after an odometry jump";
            }
          }
          // The chain as a second start. At the pose where the scan fits its predecessor, its
          // share against the map is at least the pair's (the map holds that scan; the crop is
          // exact), so a metascan result below the bound where the pair passes it is a local
          // minimum of the larger target, not a scan without overlap: a long step into new
          // ground, where most of the scan lies beyond the map and the map's older parts pull.
          // Rejecting it would stop the map from growing where the robot goes, and every later
          // scan would fail the same way (hannover1 with every third scan: 47 of 72 lost). So
          // the scan is registered against the last accepted scan (from the odometry guess and
          // from the best result), and the map registration starts again from there.
          if (strategy->needs_map_index() && icp_partner >= 0 && res &&
              !passes_inlier_ratio(res->inlier_ratio, params.rejection)) {
            const Transform T_map_j = graph.node(icp_partner).T_map_scan;
            const Transform starts[] = {guess, res->T_target_source};
            for (const Transform& start : starts) {
              if (!start.matrix().allFinite()) continue;
              const IcpResult pair = register_pair(i, icp_partner, T_map_j.inverse() * start, icp_run);
              if (!usable(pair) || !passes_inlier_ratio(pair.inlier_ratio, params.rejection)) continue;
              IcpResult r = register_scan(i, icp_partner, T_map_j * pair.T_target_source, rep);
              if (usable(r) && r.inlier_ratio > best_share) {
                rep.target_points = strategy->last_target_points();
                best_share = r.inlier_ratio;
                res = std::move(r);
                rep.start = "the chain: registered against scan " + std::to_string(icp_partner) + ", then the map";
              }
            }
          }
          // The bridge over a shortfall (RejectionParams::bridge): the scan before this one
          // was rejected just short of the bound on a long step into new ground, so the map
          // ends behind the robot and this scan lies mostly beyond it. It is registered
          // against that scan, placed at its best registered pose: when the two agree, this
          // scan is placed by the pair and the map grows again. Pairwise-iterated re-registers
          // every scan against its accepted predecessor, which the bridge skips, so not there.
          if (params.rejection.bridge && !strategy->iterates_chain() && shortfall && shortfall->index == i - 1 &&
              shortfall->share >= params.rejection.bridge_min_inlier_ratio && res &&
              !passes_inlier_ratio(res->inlier_ratio, params.rejection)) {
            const int p = shortfall->index;
            const Transform T_map_p = shortfall->T_map_scan;
            // Two starts, as the chain's: the odometry step from p, and the best result so far.
            const Transform starts[] = {odom[static_cast<std::size_t>(p)].inverse() * scan.T_odom_scan,
                                        T_map_p.inverse() * res->T_target_source};
            std::optional<IcpResult> pair;
            for (const Transform& start : starts) {
              if (!start.matrix().allFinite()) continue;
              IcpResult r = register_pair(i, p, start, icp_run);
              if (!usable(r)) continue;
              bridge_tried = std::max(bridge_tried, r.inlier_ratio);
              if (passes_inlier_ratio(r.inlier_ratio, params.rejection) && (!pair || r.inlier_ratio > pair->inlier_ratio))
                pair = std::move(r);
            }
            if (pair) {
              const Transform T_map_i = T_map_p * pair->T_target_source;
              std::string via = "the bridge: registered against scan " + std::to_string(p) +
                                " (rejected at a share of " + std::to_string(shortfall->share) +
                                ", placed at its best registration)";
              bool through_map = false;
              if (strategy->needs_map_index()) {
                // The map again from there: a scan that now passes against the map is placed by it.
                IcpResult r = register_scan(i, icp_partner, T_map_i, rep);
                if (usable(r) && passes_inlier_ratio(r.inlier_ratio, params.rejection)) {
                  rep.target_points = strategy->last_target_points();
                  res = std::move(r);
                  rep.start = via + ", then the map";
                  through_map = true;
                }
              }
              if (!through_map) {
                pair->T_target_source = T_map_i;
                res = std::move(*pair);
                rep.target_points = reduced[static_cast<std::size_t>(p)].size();
                rep.start = via;
                bridged_from = p;
              }
            }
          }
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
          if (reject && jump) reject = *jump + ", and no registration passed (" + *reject + ")";
          if (reject && bridge_tried >= 0)
            *reject += "; the bridge against scan " + std::to_string(i - 1) + " reached a share of " +
                       std::to_string(bridge_tried);
          if (!reject) T = res->T_target_source;
          // The model deviation of a registration that started from the odometry feeds the
          // adaptive distance (KISS-ICP eq. 5-7); after a jump the odometry was known wrong.
          if (!reject && !jump && bridged_from < 0) threshold.add(guess.inverse() * T, ranges.back());
        }
      }
      if (jump && !strategy->registers()) reject = jump;
    }
    rep.register_ms = ms_since(t_reg);
    graph.add_node(std::move(scan.cloud), T);
    if (i > 0)
      graph.add_edge(i - 1, i, EdgeType::kOdometry, odom[static_cast<std::size_t>(i - 1)].inverse() * odom.back(),
                     kOdometryEdgeCost, odometry_information());
    if (res && !reject && bridged_from >= 0) {
      // The bridge's pair is the edge, from p at the pose it was placed by (its own map
      // registration, which fell short of the bound; p stays out of the map).
      graph.set_pose(bridged_from, shortfall->T_map_scan);
      ++pose_version;  // an earlier scan's pose changed (the viewer and the dump follow)
      icp_partner = bridged_from;
      graph.add_edge(icp_partner, i, EdgeType::kPairwiseIcp, graph.node(icp_partner).T_map_scan.inverse() * T,
                     kIcpEdgeCost, icp_information(reduced.back(), res->rmse, res->inlier_ratio));
    } else if (res && !reject && icp_partner >= 0) {
      const EdgeType type = strategy->edge_type();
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
    // The bridge's anchor for the next scan: this one, when its share alone rejected it.
    if (!rep.accepted && res && usable(*res) && !passes_inlier_ratio(res->inlier_ratio, params.rejection))
      shortfall = Shortfall{i, res->T_target_source, res->inlier_ratio};
    else
      shortfall.reset();
    accepted.push_back(rep.accepted ? 1 : 0);
    reports.push_back(std::move(rep));
    ScanReport& out = reports.back();
    if (loop) {
      const auto t_loop = std::chrono::steady_clock::now();
      // The previous scan's detection (run beside this scan's registration and merge):
      // its edges, and a correction, which moves this scan too.
      finish_detection();
      const double waited_ms = ms_since(t_loop);
      if (i > 0 && params.loop.async) reports[static_cast<std::size_t>(i - 1)].loop_wait_ms = waited_ms;
      const auto t_own = std::chrono::steady_clock::now();
      const Transform T_i = graph.node(i).T_map_scan;
      out.T_map_scan = T_i;
      // The uncertainty grows along the step this scan's pose came from: its
      // registration partner, else (rejected) the previous scan by odometry.
      const int prev = i == 0 ? -1 : (out.accepted && icp_partner >= 0 ? icp_partner : i - 1);
      const Transform T_prev_i =
          prev < 0 ? Transform::Identity() : graph.node(prev).T_map_scan.inverse() * T_i;
      loop->add_scan(i, reduced.back(), T_i, prev, T_prev_i);
      if (out.accepted) {
        start_detection(i);
        if (!params.loop.async) finish_detection();
      }
      // Async: the bookkeeping here (the detection's own time is added when it ends);
      // synchronous: everything, the detection and a correction included.
      const double own_ms = ms_since(t_own);
      if (params.loop.async) {
        out.loop_ms += own_ms;
      } else {
        out.loop_ms = own_ms;
      }
    }
    out.time_ms = ms_since(t0);
    return out;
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
        IcpResult r = register_pair(i, prev, T_j_i_guess, icp_run);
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

  // One round of LUM-style links (RelaxMapperParams): every accepted scan j is
  // registered pairwise from the current relative pose against the nearest earlier
  // accepted scans i in reach; a registration with enough overlap becomes a
  // kLumLink edge. The previous round's links are switched off first.
  void add_links() {
    const RelaxMapperParams& rp = params.relax;
    edge_scale.resize(graph.num_edges(), 1.0);
    for (std::size_t k = 0; k < graph.num_edges(); ++k)
      if (graph.edges()[k].type == EdgeType::kLumLink) edge_scale[k] = 0.0;
    for (const std::size_t k : replaced_loop_edges) edge_scale[k] = 1.0;  // until a link replaces it again
    replaced_loop_edges.clear();
    relax_summary.loop_edges = 0;
    if (rp.link_dist <= 0.0) return;
    IcpParams link_icp = icp_run;
    if (rp.link_iterations > 0) link_icp.max_iterations = rp.link_iterations;
    const int n = static_cast<int>(reports.size());
    // The online loop edges, by their later scan: LUM takes every edge from point pairs
    // under the current poses, and a loop edge was registered by the verification's coarse
    // point-to-point ICP (loop.verify_min_dist, 0.3 m) from the poses of its time. Each
    // loop pair is registered again here as a link, beside the nearest pairs and whatever
    // its distance, and the link replaces the loop edge in this round (a pair that no
    // longer registers keeps its loop edge). With the loop edges in the relaxation as
    // they were, the simulated long-corridor laps ended 0.1-0.5 cm worse than without
    // loop closing; replaced, they end where the links alone do (docs/mapping.md).
    std::vector<std::vector<std::pair<int, std::size_t>>> loop_pairs(static_cast<std::size_t>(n));
    for (std::size_t k = 0; k < graph.num_edges(); ++k) {
      const ScanEdge& e = graph.edges()[k];
      if (e.type == EdgeType::kLoopClosure && e.to < n) loop_pairs[static_cast<std::size_t>(e.to)].emplace_back(e.from, k);
    }
    for (int j = 0; j < n; ++j) {
      if (!reports[static_cast<std::size_t>(j)].accepted) continue;
      const Transform T_map_j = graph.node(j).T_map_scan;
      std::vector<std::pair<double, int>> cand;
      for (int i = 0; i + rp.link_min_gap <= j; ++i) {
        if (!reports[static_cast<std::size_t>(i)].accepted) continue;
        const double d = (graph.node(i).T_map_scan.translation() - T_map_j.translation()).norm();
        if (d <= rp.link_dist) cand.emplace_back(d, i);
      }
      std::sort(cand.begin(), cand.end());
      if (cand.size() > static_cast<std::size_t>(rp.link_max_per_scan))
        cand.resize(static_cast<std::size_t>(rp.link_max_per_scan));
      for (const auto& pair : loop_pairs[static_cast<std::size_t>(j)]) {
        const int i = pair.first;
        const bool listed = std::any_of(cand.begin(), cand.end(), [i](const auto& c) { return c.second == i; });
        if (!listed) cand.emplace_back(-1.0, i);
      }
      for (const auto& [d, i] : cand) {
        ++relax_summary.loop_candidates;
        const Transform guess = graph.node(i).T_map_scan.inverse() * T_map_j;
        const IcpResult r = register_pair(j, i, guess, link_icp);
        if (!r.failure.empty() || !r.T_target_source.matrix().allFinite() || r.inlier_ratio < rp.link_min_overlap)
          continue;
        graph.add_edge(i, j, EdgeType::kLumLink, r.T_target_source, kIcpEdgeCost,
                       icp_information(reduced[static_cast<std::size_t>(j)], r.rmse, r.inlier_ratio));
        ++relax_summary.loop_edges;
        for (const auto& [li, k] : loop_pairs[static_cast<std::size_t>(j)])
          if (li == i && edge_scale[k] != 0.0) {  // replaced by the link
            edge_scale[k] = 0.0;
            replaced_loop_edges.push_back(k);
          }
      }
    }
    edge_scale.resize(graph.num_edges(), 1.0);
  }

  // The global relaxation: rounds of links and pose-graph relaxation until the
  // poses settle (LUM re-finds its point pairs between iterations the same way).
  void relax() {
    const auto t0 = std::chrono::steady_clock::now();
    const RelaxMapperParams& rp = params.relax;
    bool first = true;
    for (int round = 0; round < rp.rounds; ++round) {
      const std::vector<Transform> before = current_poses();
      add_links();
      const RelaxResult r = optimise({EdgeType::kPairwiseIcp, EdgeType::kMetascanIcp, EdgeType::kLoopClosure,
                                      EdgeType::kLumLink},
                                     &relax_summary.outlier_edges);
      if (first) relax_summary.initial_error = r.initial_error;
      relax_summary.outlier_bound_m = relax_outlier_bound(params.relax, icp_run);
      first = false;
      relax_summary.rounds = round + 1;
      relax_summary.iterations += r.iterations;
      relax_summary.converged = r.converged;
      relax_summary.final_error = r.final_error;
      bool moved = false;
      for (std::size_t i = 0; i < before.size() && !moved; ++i) {
        const Transform d = before[i].inverse() * graph.node(static_cast<int>(i)).T_map_scan;
        moved = translation_norm(d) > rp.round_tolerance_m || rotation_angle(d) / kDeg > rp.round_tolerance_deg;
      }
      if (!moved || rp.link_dist <= 0.0) break;
    }
    relax_summary.ran = true;
    relax_summary.time_ms = ms_since(t0);
  }

  void finish() {
    if (finished) return;
    if (loop) finish_detection();  // the last scan's
    finished = true;
    const bool iterate = strategy->iterates_chain();
    const bool relax_on = params.relax.enabled && strategy->registers();
    // Loop edges that agreed with the poses when they were found were added to the
    // graph without a correction; the last correction (if any) came before some of
    // them. One more optimisation of the graph puts them to use (e.g. the revisits
    // of a lap after the last closure), with the same outlier switch-off.
    const bool loop_final = loop && loop_edges_unrelaxed > 0 && !relax_on;
    if ((!iterate && !relax_on && !loop_final) || reports.size() < 2) {
      if (map_moved) rebuild_map();  // the density bound over the moved points again
      return;
    }
    const std::vector<Transform> old = current_poses();
    if (iterate) iterate_chain();
    if (loop_final) {
      optimise({EdgeType::kLoopClosure}, nullptr);
      loop_edges_unrelaxed = 0;
    }
    if (relax_on) relax();
    bool changed = false;
    for (std::size_t i = 0; i < reports.size(); ++i)
      changed = changed || !(graph.node(static_cast<int>(i)).T_map_scan.matrix() == old[i].matrix());
    if (changed) ++pose_version;
    if (changed || map_moved) rebuild_map();  // from the refined poses
  }

  // Starts the loop detection for scan j (accepted, already in the loop closer) on the
  // run as it is now: beside the mapper with params.loop.async, else at once.
  void start_detection(int j) {
    auto d = std::make_unique<Detection>();
    d->j = j;
    d->poses = current_poses();
    d->accepted = accepted;
    d->reduced.assign(reduced.begin(), reduced.end());  // views: the scans' buffers never move
    d->registration = icp_run;                          // the next scan changes icp_run
    d->graph = graph.without_clouds();
    d->edge_scale = edge_scale;
    d->edge_scale.resize(graph.num_edges(), 1.0);
    Detection* job = d.get();
    detection = std::move(d);
    auto run = [this, job] {
      const auto t = std::chrono::steady_clock::now();
      const LoopContext ctx{job->reduced, job->poses, job->accepted, &job->registration};
      job->edges = loop->detect(job->j, ctx, &job->correct);
      job->ms = ms_since(t);
      if (!job->correct) return;
      const auto t_correct = std::chrono::steady_clock::now();
      for (const LoopEdge& e : job->edges)
        job->graph.add_edge(e.i, e.j, EdgeType::kLoopClosure, e.T_i_j, kIcpEdgeCost, e.information);
      // The newest edge (scan j's) carries the correction.
      job->corrected = corrected_poses(job->graph, job->edge_scale, job->edges.back(), params, job->registration);
      job->correct_ms = ms_since(t_correct);
    };
    if (params.loop.async) {
      detect_done = std::async(std::launch::async, run);
    } else {
      run();
    }
  }

  // Waits for the detection started last (if any) and applies it: its loop edges join the
  // graph, and when they close a loop the poses are corrected and the map moves with them
  // (pose_version). Scan j's report gets the figures.
  void finish_detection() {
    if (!detection) return;
    if (detect_done.valid()) detect_done.get();  // rethrows what the detection threw
    const std::unique_ptr<Detection> d = std::move(detection);
    ScanReport& rep = reports[static_cast<std::size_t>(d->j)];
    std::vector<std::size_t> added;
    for (const LoopEdge& e : d->edges)
      added.push_back(graph.add_edge(e.i, e.j, EdgeType::kLoopClosure, e.T_i_j, kIcpEdgeCost, e.information));
    rep.loop_edges = static_cast<int>(d->edges.size());
    loop_edges_unrelaxed += rep.loop_edges;
    rep.loop_ms += d->ms;
    if (d->correct) {
      const auto t_apply = std::chrono::steady_clock::now();
      apply_correction(*d, added);
      rep.loop_apply_ms = ms_since(t_apply);
      rep.loop_correct_ms = d->correct_ms + rep.loop_apply_ms;
      rep.loop_ms += rep.loop_correct_ms;
      rep.loop_closed = true;
    }
    rep.T_map_scan = graph.node(d->j).T_map_scan;
    const std::vector<LoopEvent>& all = loop->events();
    events.insert(events.end(), all.begin() + static_cast<std::ptrdiff_t>(events.size()), all.end());
  }

  // Last member: destroyed first, so a running detection ends before what it reads.
  std::future<void> detect_done;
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
const std::vector<LoopEvent>& Mapper::loop_events() const { return impl_->events; }
int Mapper::loop_closures() const { return impl_->closures; }
void Mapper::settle_loop_detection() {
  if (impl_->loop && !impl_->finished) impl_->finish_detection();
}

}  // namespace rescuemap
