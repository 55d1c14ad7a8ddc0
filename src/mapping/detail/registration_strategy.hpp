#pragma once
// The Mapper's strategies (SYSTEM.md §6; MapperParams::strategy) as objects: what
// a new scan is registered against and how, which graph edge the result becomes,
// and what the strategy does at the end. The Mapper's loop (add_scan: guesses,
// rejection rules, the graph, loop closing) is the same for all of them.
//
//   odometry           no registration: the odometry pose is kept
//   pairwise           against the last accepted scan (its own frame), 3DTK -a 1
//   pairwise-iterated  the same, then passes over the chain at the end ("Paarweise Registrierung II")
//   metascan           against the map of every merged scan (MapStore), 3DTK's metascan

#include <memory>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "rescuemap/icp/icp.hpp"
#include "rescuemap/mapping/map_store.hpp"
#include "rescuemap/mapping/mapper_params.hpp"
#include "rescuemap/mapping/scan_graph.hpp"

namespace rescuemap::mapping_detail {

// What a strategy reads of the Mapper's state (owned by the Mapper).
struct StrategyContext {
  const std::vector<std::vector<Point3f>>& reduced;  // per scan, own frame
  // Per scan, own frame: its GICP covariances (each scan's, estimated once, which the
  // registrations use as source and the map keeps); empty unless the minimiser is GICP.
  const std::vector<std::vector<Covariance3f>>& covariances;
  const ScanGraph& graph;                            // current poses
  MapStore& map;
  const MapperParams& params;
};

class RegistrationStrategy {
 public:
  virtual ~RegistrationStrategy() = default;
  // False for odometry: scans keep their odometry pose, nothing is registered.
  virtual bool registers() const { return true; }
  // Whether online loop closing runs with this strategy (MapperParams::loop).
  virtual bool closes_loops() const { return false; }
  // Passes over the chain in finish() (pairwise-iterated).
  virtual bool iterates_chain() const { return false; }
  // Whether the map store keeps an index for registrations (metascan).
  virtual bool needs_map_index() const { return false; }
  virtual EdgeType edge_type() const = 0;
  // The graph partner of scan i's registration (the scan its edge starts at), given the
  // last accepted scan (-1 if none).
  virtual int partner(int i, int last_accepted) const = 0;
  // Why scan i cannot be registered now (e.g. an empty metascan), or nothing.
  virtual std::optional<std::string> unavailable(const StrategyContext&) const { return std::nullopt; }
  // Registers reduced scan i from the guess T_map_i⁰; the result is T_map_i.
  virtual IcpResult register_scan(const StrategyContext& ctx, int i, int partner, const Transform& guess,
                                  const IcpParams& icp) = 0;
  // Registrations run again against the whole map because a cropped target could not
  // vouch for the result (metascan_crop).
  virtual std::size_t crop_fallbacks() const { return 0; }
  // Points of the target the last register_scan matched against (0: not tracked).
  virtual std::size_t last_target_points() const { return 0; }
  // Registers reduced scan i against scan j (own frames) from the guess T_j_i⁰: the pairwise
  // step every strategy shares (chain iteration, relaxation links).
  IcpResult register_pair(const StrategyContext& ctx, int i, int j, const Transform& T_j_i_guess,
                          const IcpParams& icp);

 protected:
  explicit RegistrationStrategy(const MapperParams& p) : pair_target_(p.search_backend, p.search) {}

 private:
  ScanTargetCache pair_target_;
};

std::unique_ptr<RegistrationStrategy> make_strategy(const MapperParams& params);

}  // namespace rescuemap::mapping_detail
