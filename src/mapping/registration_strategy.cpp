#include "detail/registration_strategy.hpp"

#include <algorithm>
#include <cmath>

#include "rescuemap/core/error.hpp"

namespace rescuemap::mapping_detail {

namespace {

// Scan i's cached covariances when GICP runs with them (else icp() estimates them).
std::span<const Covariance3f> cached_covariances(const StrategyContext& ctx, int i, const IcpParams& icp) {
  if (!uses_covariances(icp.minimizer) || ctx.covariances.empty()) return {};
  return ctx.covariances[static_cast<std::size_t>(i)];
}

// ICP of scan i (its reduced points) with its cached source covariances where there are some.
IcpResult icp_scan(const StrategyContext& ctx, const RegistrationTarget& target, int i, const Transform& guess,
                   const IcpParams& icp) {
  const std::span<const Point3f> scan = ctx.reduced[static_cast<std::size_t>(i)];
  const std::span<const Covariance3f> covs = cached_covariances(ctx, i, icp);
  if (uses_covariances(icp.minimizer) && covs.size() == scan.size() && !scan.empty())
    return rescuemap::icp(target, scan, covs, guess, icp);
  return rescuemap::icp(target, scan, guess, icp);
}

}  // namespace

IcpResult RegistrationStrategy::register_pair(const StrategyContext& ctx, int i, int j, const Transform& T_j_i_guess,
                                              const IcpParams& icp) {
  const RegistrationTarget& target =
      pair_target_.target(j, ctx.reduced[static_cast<std::size_t>(j)], icp, cached_covariances(ctx, j, icp));
  return icp_scan(ctx, target, i, T_j_i_guess, icp);
}

namespace {

class OdometryStrategy final : public RegistrationStrategy {
 public:
  explicit OdometryStrategy(const MapperParams& p) : RegistrationStrategy(p) {}
  bool registers() const override { return false; }
  EdgeType edge_type() const override { return EdgeType::kOdometry; }
  int partner(int, int) const override { return -1; }
  IcpResult register_scan(const StrategyContext&, int, int, const Transform&, const IcpParams&) override {
    throw std::logic_error("the odometry strategy registers nothing");
  }
};

// Pairwise (and pairwise-iterated): against the last accepted scan, else the previous one.
class PairwiseStrategy final : public RegistrationStrategy {
 public:
  PairwiseStrategy(const MapperParams& p, bool iterated) : RegistrationStrategy(p), iterated_(iterated) {}
  bool closes_loops() const override { return !iterated_; }
  bool iterates_chain() const override { return iterated_; }
  EdgeType edge_type() const override { return EdgeType::kPairwiseIcp; }
  int partner(int i, int last_accepted) const override { return last_accepted >= 0 ? last_accepted : i - 1; }
  IcpResult register_scan(const StrategyContext& ctx, int i, int partner, const Transform& guess,
                          const IcpParams& icp) override {
    const Transform T_map_j = ctx.graph.node(partner).T_map_scan;
    IcpResult res = register_pair(ctx, i, partner, T_map_j.inverse() * guess, icp);
    res.T_target_source = T_map_j * res.T_target_source;  // now T_map_i
    return res;
  }

 private:
  bool iterated_;
};

// Metascan: against every merged scan at once (the map store's index), cropped to where
// the scan's correspondences can come from (MapperParams::metascan_crop).
class MetascanStrategy final : public RegistrationStrategy {
 public:
  explicit MetascanStrategy(const MapperParams& p)
      : RegistrationStrategy(p), crop_(p.metascan_crop), margin_(p.metascan_crop_margin) {}
  bool closes_loops() const override { return true; }
  bool needs_map_index() const override { return true; }
  EdgeType edge_type() const override { return EdgeType::kMetascanIcp; }
  int partner(int, int last_accepted) const override { return last_accepted; }
  std::optional<std::string> unavailable(const StrategyContext& ctx) const override {
    if (ctx.map.size() == 0) return std::string("empty metascan (no earlier scan was merged)");
    return std::nullopt;
  }
  // The crop: every correspondence of a source point q lies within max_dist of q (the
  // schedule only shrinks). The index is built over the map points within a ball around
  // the guess's position, of radius r + (1 + m) max_dist (r: the scan's largest range;
  // the reach, max_dist, plus a margin of m max_dist for the scan's motion during ICP,
  // MapperParams::metascan_crop_margin, 2 by default). The ball holds the scan at every
  // heading, so the yaw hypotheses after an odometry jump share one cropped index
  // (MapStore keeps it while the map is unchanged). When the result puts some scan point
  // closer than the reach to the ball's surface, its final correspondences could have
  // come from outside: the scan is registered again against the whole map
  // (crop_fallbacks()). So the final correspondences are the whole map's (another tree
  // can break an exact distance tie otherwise, docs/mapping.md "The crop"), and the
  // per-scan index build and target features stay bounded by the scan's surroundings
  // instead of growing with the map.
  IcpResult register_scan(const StrategyContext& ctx, int i, int, const Transform& guess,
                          const IcpParams& icp) override {
    const std::span<const Point3f> scan = ctx.reduced[static_cast<std::size_t>(i)];
    if (!crop_ || scan.empty()) return whole_map(ctx, i, guess, icp);
    double range2 = 0.0;
    for (const Point3f& p : scan) range2 = std::max(range2, static_cast<double>(p.squaredNorm()));
    const double radius = std::sqrt(range2) + (1.0 + margin_) * icp.max_dist;
    const Eigen::Vector3d centre = guess.translation();
    const RegistrationTarget& cropped = ctx.map.target(icp, centre, radius);
    last_target_points_ = cropped.points.size();
    IcpResult r = icp_scan(ctx, cropped, i, guess, icp);
    // A failed or non-finite result may have run out of the ball: the whole map decides.
    // Otherwise every point's neighbours within the reach lie inside the ball if the point
    // lies within radius - max_dist of the centre.
    const double inner = radius - icp.max_dist;
    const Eigen::Matrix3d R = r.T_target_source.linear();
    const Eigen::Vector3d t = r.T_target_source.translation() - centre;
    double far2 = 0.0;
    for (const Point3f& p : scan) far2 = std::max(far2, (R * p.cast<double>() + t).squaredNorm());
    if (r.failure.empty() && r.T_target_source.matrix().allFinite() && far2 <= inner * inner) return r;
    ++crop_fallbacks_;
    return whole_map(ctx, i, guess, icp);
  }
  std::size_t crop_fallbacks() const override { return crop_fallbacks_; }
  std::size_t last_target_points() const override { return last_target_points_; }

 private:
  IcpResult whole_map(const StrategyContext& ctx, int i, const Transform& guess, const IcpParams& icp) {
    const RegistrationTarget& all = ctx.map.target(icp);
    last_target_points_ = all.points.size();
    return icp_scan(ctx, all, i, guess, icp);
  }
  bool crop_;
  double margin_;
  std::size_t crop_fallbacks_ = 0;
  std::size_t last_target_points_ = 0;
};

}  // namespace

std::unique_ptr<RegistrationStrategy> make_strategy(const MapperParams& params) {
  switch (params.strategy) {
    case Strategy::kOdometry: return std::make_unique<OdometryStrategy>(params);
    case Strategy::kPairwise: return std::make_unique<PairwiseStrategy>(params, false);
    case Strategy::kPairwiseIterated: return std::make_unique<PairwiseStrategy>(params, true);
    case Strategy::kMetascan: return std::make_unique<MetascanStrategy>(params);
  }
  throw InvalidArgument("unknown mapping strategy");
}

}  // namespace rescuemap::mapping_detail
