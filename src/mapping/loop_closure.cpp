#include "rescuemap/mapping/loop_closure.hpp"

#include <algorithm>
#include <cmath>
#include <memory>
#include <utility>

#include <cstdio>

#include "rescuemap/core/error.hpp"
#include "rescuemap/core/rotation.hpp"
#include "rescuemap/core/units.hpp"
#include "rescuemap/icp/icp.hpp"
#include "rescuemap/icp/target_features.hpp"
#include "rescuemap/mapping/pose_graph.hpp"
#include "rescuemap/mapping/mapper_schema.hpp"

namespace rescuemap {

namespace {

// The scan's roll and pitch of T_map_scan, yaw removed: levelled = L · p.
Eigen::Matrix3d levelling(const Transform& T_map_scan) {
  const Eigen::Matrix3d R = T_map_scan.linear();
  const double yaw = std::atan2(R(1, 0), R(0, 0));
  return Eigen::AngleAxisd(-yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix() * R;
}

std::string printf_string(const char* fmt, double a, double b) {
  char buf[160];
  std::snprintf(buf, sizeof buf, fmt, a, b);
  return buf;
}

std::pair<double, double> magnitude(const Transform& D) {
  return {translation_norm(D), rotation_angle(D) / kDeg};
}

}  // namespace

void LoopClosureParams::validate() const {
  config::check(loop_schema(), *this, "loop.");  // every range, drift and scan_context_ included
  // Cross-field rules: the search radius grows from min_radius to max_radius, the
  // verification distance shrinks from verify_max_dist to verify_min_dist.
  require_in_range("loop.max_radius", max_radius, min_radius, 1e4);
  require_in_range("loop.verify_min_dist", verify_min_dist, 1e-6, verify_max_dist);
}

LoopCloser::LoopCloser(LoopClosureParams params, IcpParams icp_base, SearchParams search)
    : params_(std::move(params)), icp_(std::move(icp_base)), search_(search) {
  params_.validate();
  icp_.validate();
  search_.validate();
}

void LoopCloser::add_scan(int j, std::span<const Point3f> reduced, const Transform& T_map_j, int prev,
                          const Transform& T_prev_j) {
  if (j != static_cast<int>(sigma_.size())) throw std::logic_error("LoopCloser::add_scan: scans out of order");
  if (prev < 0) {
    sigma_.push_back(Matrix6d::Zero());
  } else {
    sigma_.push_back(compound_covariance(sigma_[static_cast<std::size_t>(prev)], T_prev_j,
                                         step_covariance(T_prev_j, params_.drift)));
  }
  if (params_.enabled && params_.descriptor) {
    std::vector<Point3f> lev(reduced.begin(), reduced.end());
    const Eigen::Matrix3f L = levelling(T_map_j).cast<float>();
    for (Point3f& p : lev) p = L * p;
    contexts_.push_back(make_scan_context(lev, params_.scan_context));
  } else {
    contexts_.emplace_back();
  }
}

double LoopCloser::search_radius(int j) const {
  // Position σ: the trace of the translation block is the same in any frame.
  const double var = sigma_.at(static_cast<std::size_t>(j)).bottomRightCorner<3, 3>().trace();
  return std::clamp(params_.sigma_factor * std::sqrt(std::max(var, 0.0)), params_.min_radius, params_.max_radius);
}

void LoopCloser::loop_closed(int i, int j) {
  Matrix6d& sj = sigma_.at(static_cast<std::size_t>(j));
  const Matrix6d si = sigma_.at(static_cast<std::size_t>(i)) + step_covariance(Transform::Identity(), params_.drift);
  if (si.trace() < sj.trace()) sj = si;
}

std::optional<LoopEdge> LoopCloser::verify(int i, int j, const LoopContext& ctx, const Transform& T_i_j_guess,
                                           const std::string& source) {
  LoopEvent ev;
  ev.i = i;
  ev.j = j;
  ev.source = source;
  // Target: the accepted scans around i, in i's frame.
  const int n = static_cast<int>(ctx.reduced.size());
  const Transform T_i_map = ctx.poses[static_cast<std::size_t>(i)].inverse();
  std::vector<Point3f> target;
  for (int k = std::max(0, i - params_.submap_half_width); k <= std::min(n - 1, i + params_.submap_half_width); ++k) {
    // The submap stays in the old part of the run: scans near j would make j match itself.
    if (!ctx.accepted[static_cast<std::size_t>(k)] || !eligible_[static_cast<std::size_t>(k)]) continue;
    std::vector<Point3f> pts(ctx.reduced[static_cast<std::size_t>(k)].begin(), ctx.reduced[static_cast<std::size_t>(k)].end());
    transform_in_place(T_i_map * ctx.poses[static_cast<std::size_t>(k)], pts);
    target.insert(target.end(), pts.begin(), pts.end());
  }
  // Every second point of scan j: the verification only has to tell a match from a
  // non-match and place it to a few cm; the edge's information uses all points.
  std::vector<Point3f> source_pts;
  {
    const std::span<const Point3f> all = ctx.reduced[static_cast<std::size_t>(j)];
    source_pts.reserve(all.size() / 2 + 1);
    for (std::size_t k = 0; k < all.size(); k += 2) source_pts.push_back(all[k]);
  }
  if (target.size() < 10 || source_pts.size() < 10) {
    ev.outcome = "refused: too few points";
    events_.push_back(ev);
    return std::nullopt;
  }
  const std::unique_ptr<NearestNeighborIndex> tree = make_nn_index("kdtree", search_);
  tree->build(target);
  RegistrationTarget tgt;
  tgt.index = tree.get();
  tgt.points = target;
  IcpParams p = icp_;
  // The verification is point-to-point: it only has to tell a match from a non-match,
  // and the submap is built per candidate, so normals or covariances would cost more than ICP.
  p.minimizer = icp_.minimizer == MinimizerKind::kPointToPlane || uses_covariances(icp_.minimizer)
                    ? MinimizerKind::kSvd
                    : icp_.minimizer;
  p.max_dist = params_.verify_max_dist;
  p.min_dist = params_.verify_min_dist;
  p.max_iterations = params_.verify_iterations;
  // Reach the final distance after about two thirds of the iterations (coarse to fine).
  p.shrink = std::pow(params_.verify_min_dist / params_.verify_max_dist,
                      1.0 / std::max(1.0, 0.66 * params_.verify_iterations));
  p.epsilon = 0.0;
  const IcpResult r = icp(tgt, source_pts, T_i_j_guess, p);
  ev.inlier_ratio = r.inlier_ratio;
  ev.rmse = r.rmse;
  const Transform T_cur = T_i_map * ctx.poses[static_cast<std::size_t>(j)];
  std::tie(ev.correction_m, ev.correction_deg) = magnitude(r.T_target_source.inverse() * T_cur);
  if (!r.failure.empty() || !r.T_target_source.matrix().allFinite()) {
    ev.outcome = "refused: registration failed" + (r.failure.empty() ? std::string() : ": " + r.failure);
    events_.push_back(ev);
    return std::nullopt;
  }
  if (r.inlier_ratio < params_.min_overlap) {
    ev.outcome = printf_string("refused: overlap %.2f < %.2f", r.inlier_ratio, params_.min_overlap);
    events_.push_back(ev);
    return std::nullopt;
  }
  LoopEdge e;
  e.i = i;
  e.j = j;
  e.T_i_j = r.T_target_source;
  e.inlier_ratio = r.inlier_ratio;
  e.rmse = r.rmse;
  if (params_.refine && ctx.registration != nullptr) {
    const IcpParams& reg = *ctx.registration;
    // The mapper's final distance: the floor of its schedule, or its fixed distance.
    const double fine = final_distance(reg);
    // Only where the mapper resolves at least twice finer than the verification: a
    // second registration to about the same distance only adds another local step
    // (hannover1's 0.2 m floor against 0.3 m made its revisits 4 mm worse).
    if (fine <= 0.5 * params_.verify_min_dist) {
      IcpParams q = reg;
      q.max_dist = params_.verify_min_dist;
      q.min_dist = fine;
      q.shrink = std::pow(fine / params_.verify_min_dist, 1.0 / 10.0);  // at the final distance after 10 iterations
      q.max_iterations = std::max(params_.verify_iterations, 20);
      const TargetFeatures features = target_features(tgt.points, q);
      features.attach(tgt);
      const std::span<const Point3f> all = ctx.reduced[static_cast<std::size_t>(j)];
      const IcpResult f = icp(tgt, all, r.T_target_source, q);
      // A refinement refines: it may move the verified edge by less than the
      // verification's final distance (what that registration could not tell apart).
      // More is a slide, e.g. point-to-plane along a corridor whose walls do not hold it
      // (two consecutive scans' slid edges agreed on a place 1.2 m off and passed the
      // cycle check); such an edge keeps the verification's pose.
      const auto [moved_m, moved_deg] = magnitude(r.T_target_source.inverse() * f.T_target_source);
      const bool slid = moved_m > params_.verify_min_dist || moved_deg > params_.agree_deg;
      if (f.failure.empty() && f.T_target_source.matrix().allFinite() && !slid) {
        e.T_i_j = f.T_target_source;
        e.rmse = f.rmse;
        std::tie(ev.correction_m, ev.correction_deg) = magnitude(f.T_target_source.inverse() * T_cur);
        ev.rmse = f.rmse;
      } else if (slid) {
        ev.note = printf_string("refinement moved %.2f m / %.2f deg: kept the verified pose", moved_m, moved_deg);
      }
    }
  }
  events_.push_back(ev);  // the outcome is filled in by detect()
  e.information = icp_information(ctx.reduced[static_cast<std::size_t>(j)], e.rmse, e.inlier_ratio);
  return e;
}

bool LoopCloser::consistent(const LoopEdge& a, const LoopEdge& b, const LoopContext& ctx) const {
  auto pose = [&](int k) -> const Transform& { return ctx.poses[static_cast<std::size_t>(k)]; };
  // T_ia_ja · T_ja_jb · T_jb_ib · T_ib_ia should be the identity.
  const Transform cycle = a.T_i_j * (pose(a.j).inverse() * pose(b.j)) * b.T_i_j.inverse() *
                          (pose(b.i).inverse() * pose(a.i));
  const auto [m, deg] = magnitude(cycle);
  return m <= params_.consistency_m && deg <= params_.consistency_deg;
}

std::vector<LoopEdge> LoopCloser::detect(int j, const LoopContext& ctx, bool* correct) {
  *correct = false;
  std::vector<LoopEdge> out;
  // Pending edges that waited too long expire.
  for (auto it = pending_.begin(); it != pending_.end();) {
    if (j - it->j > params_.confirm_window) {
      LoopEvent ev;
      ev.i = it->i;
      ev.j = it->j;
      ev.source = "pending";
      ev.outcome = "expired: no second loop edge confirmed it";
      events_.push_back(ev);
      it = pending_.erase(it);
    } else {
      ++it;
    }
  }
  if (!params_.enabled || !ctx.accepted[static_cast<std::size_t>(j)]) return out;
  const Transform& T_map_j = ctx.poses[static_cast<std::size_t>(j)];
  const double radius = search_radius(j);
  // Which earlier scans may close a loop with j: at least min_gap scans back, or, in a
  // small place where a loop is shorter than min_gap scans, a position candidate (within
  // r_j) the run has left the search radius since (some scan between it and j lies farther
  // than r_j from j): the robot went away and came back, so the two scans are not
  // neighbours on the chain.
  // min_excursion_gap scans at least keep the verification submap off j's own neighbours.
  eligible_.assign(static_cast<std::size_t>(j) + 1, 0);
  bool left = false;
  int n_eligible = 0;
  for (int k = j - 1; k >= 0; --k) {
    const bool gap = j - k >= params_.min_gap;
    const bool excursion = params_.excursion && left && j - k >= params_.min_excursion_gap;
    eligible_[static_cast<std::size_t>(k)] = gap || excursion ? 1 : 0;
    n_eligible += eligible_[static_cast<std::size_t>(k)];
    left = left || (ctx.poses[static_cast<std::size_t>(k)].translation() - T_map_j.translation()).norm() > radius;
  }
  if (n_eligible == 0) return out;
  std::vector<std::pair<double, int>> near;
  for (int i = 0; i < j; ++i) {
    if (!eligible_[static_cast<std::size_t>(i)] || !ctx.accepted[static_cast<std::size_t>(i)]) continue;
    const double d = (ctx.poses[static_cast<std::size_t>(i)].translation() - T_map_j.translation()).norm();
    if (d <= radius) near.emplace_back(d, i);
  }
  std::sort(near.begin(), near.end());
  // Candidates a few scans apart see nearly the same; spread them along the old path.
  std::vector<std::pair<int, Transform>> cands;
  std::vector<std::string> sources;
  // While the run follows an old path whose loop edges already agree (the scan before
  // got one), the nearest position candidate is enough: the others would only confirm.
  const bool tracking = last_agreeing_ == j - 1;
  const int max_position = tracking ? std::min(1, params_.max_candidates) : params_.max_candidates;
  for (const auto& [d, i] : near) {
    if (static_cast<int>(cands.size()) >= max_position) break;
    bool close = false;
    for (const auto& c : cands) close = close || std::abs(c.first - i) <= params_.submap_half_width;
    if (close) continue;
    cands.emplace_back(i, ctx.poses[static_cast<std::size_t>(i)].inverse() * T_map_j);
    sources.emplace_back("position");
  }
  if (params_.descriptor && !tracking && !contexts_[static_cast<std::size_t>(j)].empty()) {
    // Preselect by ring key (rotation invariant), then the full column-shift match.
    std::vector<std::pair<double, int>> keyed;
    // Descriptor candidates lie anywhere, so only the scan-gap rule applies to them: the
    // excursion rule says something only for a scan within r_j (on a straight road every
    // scan a few radii back has been "left").
    for (int i = 0; i + params_.min_gap <= j; ++i)
      if (ctx.accepted[static_cast<std::size_t>(i)] && !contexts_[static_cast<std::size_t>(i)].empty())
        keyed.emplace_back(ring_key_distance(contexts_[static_cast<std::size_t>(j)],
                                             contexts_[static_cast<std::size_t>(i)]), i);
    const std::size_t keep = std::min<std::size_t>(keyed.size(), 10);
    std::partial_sort(keyed.begin(), keyed.begin() + static_cast<std::ptrdiff_t>(keep), keyed.end());
    int best_i = -1;
    ScanContextMatch best;
    for (std::size_t k = 0; k < keep; ++k) {
      const int i = keyed[k].second;
      const ScanContextMatch m =
          match_scan_context(contexts_[static_cast<std::size_t>(j)], contexts_[static_cast<std::size_t>(i)]);
      if (m.distance < best.distance) {
        best = m;
        best_i = i;
      }
    }
    bool known = false;
    for (const auto& c : cands) known = known || std::abs(c.first - best_i) <= params_.submap_half_width;
    if (best_i >= 0 && !known && best.distance <= params_.descriptor_max_distance) {
      // The scanners stood at about the same place; the yaw from the descriptor, the
      // levelling from each scan's own roll and pitch.
      const Eigen::Matrix3d Li = levelling(ctx.poses[static_cast<std::size_t>(best_i)]);
      const Eigen::Matrix3d Lj = levelling(T_map_j);
      const Eigen::Matrix3d R =
          Li.transpose() * Eigen::AngleAxisd(best.yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix() * Lj;
      cands.emplace_back(best_i, make_transform(R, Eigen::Vector3d::Zero()));
      sources.emplace_back("descriptor");
    }
  }
  for (std::size_t c = 0; c < cands.size(); ++c) {
    const auto [i, guess] = cands[c];
    std::optional<LoopEdge> e = verify(i, j, ctx, guess, sources[c]);
    if (!e) continue;
    LoopEvent& ev = events_.back();
    if (ev.correction_m <= params_.agree_m && ev.correction_deg <= params_.agree_deg) {
      ev.outcome = "accepted: agrees with the current poses";
      out.push_back(*e);
      last_agreeing_ = j;
      continue;
    }
    bool confirmed = false;
    for (auto it = pending_.begin(); it != pending_.end(); ++it) {
      if (!consistent(*it, *e, ctx)) continue;
      ev.outcome = "accepted: confirms the pending edge " + std::to_string(it->i) + "-" + std::to_string(it->j);
      out.push_back(*it);
      out.push_back(*e);
      pending_.erase(it);
      confirmed = true;
      *correct = true;
      break;
    }
    if (!confirmed) {
      ev.outcome = "pending: needs a second consistent edge";
      pending_.push_back(*e);
    }
  }
  return out;
}

}  // namespace rescuemap
