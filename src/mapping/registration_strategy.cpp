#include "detail/registration_strategy.hpp"

#include "rescuemap/core/error.hpp"

namespace rescuemap::mapping_detail {

IcpResult RegistrationStrategy::register_pair(const StrategyContext& ctx, int i, int j, const Transform& T_j_i_guess,
                                              const IcpParams& icp) {
  const RegistrationTarget& target = pair_target_.target(j, ctx.reduced[static_cast<std::size_t>(j)], icp);
  return rescuemap::icp(target, ctx.reduced[static_cast<std::size_t>(i)], T_j_i_guess, icp);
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

// Metascan: against every merged scan at once (the map store's index).
class MetascanStrategy final : public RegistrationStrategy {
 public:
  explicit MetascanStrategy(const MapperParams& p) : RegistrationStrategy(p) {}
  bool closes_loops() const override { return true; }
  bool needs_map_index() const override { return true; }
  EdgeType edge_type() const override { return EdgeType::kMetascanIcp; }
  int partner(int, int last_accepted) const override { return last_accepted; }
  std::optional<std::string> unavailable(const StrategyContext& ctx) const override {
    if (ctx.map.size() == 0) return std::string("empty metascan (no earlier scan was merged)");
    return std::nullopt;
  }
  IcpResult register_scan(const StrategyContext& ctx, int i, int, const Transform& guess,
                          const IcpParams& icp) override {
    return rescuemap::icp(ctx.map.target(icp), ctx.reduced[static_cast<std::size_t>(i)], guess, icp);
  }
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
