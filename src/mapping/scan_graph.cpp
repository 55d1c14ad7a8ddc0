#include "rescuemap/mapping/scan_graph.hpp"

#include <cmath>
#include <algorithm>
#include <functional>
#include <limits>
#include <queue>
#include <string>
#include <utility>

#include <Eigen/Cholesky>

#include "rescuemap/core/error.hpp"

namespace rescuemap {

std::string edge_type_name(EdgeType type) {
  switch (type) {
    case EdgeType::kOdometry: return "odometry";
    case EdgeType::kPairwiseIcp: return "pairwise";
    case EdgeType::kMetascanIcp: return "metascan";
    case EdgeType::kLoopClosure: return "loop";
    case EdgeType::kLumLink: return "link";
  }
  return "unknown";
}

void ScanGraph::check_node(int index, const char* what) const {
  if (index < 0 || static_cast<std::size_t>(index) >= nodes_.size())
    throw InvalidArgument(std::string(what) + " = " + std::to_string(index) + " is not a node of the scan graph [0, " +
                          std::to_string(static_cast<long>(nodes_.size()) - 1) + "]");
}

int ScanGraph::add_node(PointCloud cloud, const Transform& T_map_scan) {
  ScanNode n;
  n.index = static_cast<int>(nodes_.size());
  n.cloud = std::move(cloud);
  n.T_map_scan = T_map_scan;
  nodes_.push_back(std::move(n));
  return nodes_.back().index;
}

std::size_t ScanGraph::add_edge(int from, int to, EdgeType type, const Transform& T_from_to, double cost,
                                double information) {
  check_node(from, "edge.from");
  check_node(to, "edge.to");
  if (from == to) throw InvalidArgument("scan graph edge from node " + std::to_string(from) + " to itself");
  if (!(cost > 0.0) || !std::isfinite(cost)) throw InvalidArgument("edge cost must be finite and > 0");
  if (!(information > 0.0) || !std::isfinite(information))
    throw InvalidArgument("edge information must be finite and > 0");
  ScanEdge e;
  e.from = from;
  e.to = to;
  e.type = type;
  e.T_from_to = T_from_to;
  e.T_to_from = T_from_to.inverse();
  e.cost = cost;
  e.information = information;
  e.information_matrix = information * Eigen::Matrix<double, 6, 6>::Identity();
  edges_.push_back(e);
  const std::size_t id = edges_.size() - 1;
  nodes_[static_cast<std::size_t>(from)].edges.push_back(id);
  nodes_[static_cast<std::size_t>(to)].edges.push_back(id);
  return id;
}

std::size_t ScanGraph::add_edge(int from, int to, EdgeType type, const Transform& T_from_to, double cost,
                                const Eigen::Matrix<double, 6, 6>& information_matrix) {
  if (!information_matrix.allFinite()) throw InvalidArgument("edge information matrix is not finite");
  if (!information_matrix.isApprox(information_matrix.transpose(), 1e-9))
    throw InvalidArgument("edge information matrix is not symmetric");
  const Eigen::LDLT<Eigen::Matrix<double, 6, 6>> ldlt(information_matrix);
  if (ldlt.info() != Eigen::Success || !ldlt.isPositive() || !(ldlt.vectorD().minCoeff() > 0.0))
    throw InvalidArgument("edge information matrix is not positive definite");
  const std::size_t id = add_edge(from, to, type, T_from_to, cost, information_matrix.trace() / 6.0);
  edges_[id].information_matrix = information_matrix;
  return id;
}

const ScanNode& ScanGraph::node(int index) const {
  check_node(index, "node");
  return nodes_[static_cast<std::size_t>(index)];
}

ScanGraph ScanGraph::without_clouds() const {
  ScanGraph g;
  g.nodes_.reserve(nodes_.size());
  for (const ScanNode& n : nodes_) {
    ScanNode c;
    c.index = n.index;
    c.T_map_scan = n.T_map_scan;
    c.edges = n.edges;
    g.nodes_.push_back(std::move(c));
  }
  g.edges_ = edges_;
  return g;
}

void ScanGraph::set_pose(int index, const Transform& T_map_scan) {
  check_node(index, "node");
  nodes_[static_cast<std::size_t>(index)].T_map_scan = T_map_scan;
}

const Transform& ScanGraph::transform_from(const ScanEdge& edge, int from_node) {
  return from_node == edge.from ? edge.T_from_to : edge.T_to_from;
}

std::optional<GraphPath> ScanGraph::shortest_path(int from, int to) const {
  return shortest_path(from, to, {EdgeType::kOdometry, EdgeType::kPairwiseIcp, EdgeType::kMetascanIcp,
                                  EdgeType::kLoopClosure});
}

std::optional<GraphPath> ScanGraph::shortest_path(int from, int to, const std::vector<EdgeType>& allowed) const {
  check_node(from, "from");
  check_node(to, "to");
  auto is_allowed = [&](EdgeType t) {
    for (EdgeType a : allowed)
      if (a == t) return true;
    return false;
  };
  const std::size_t n = nodes_.size();
  constexpr double kInf = std::numeric_limits<double>::infinity();
  constexpr std::size_t kNoEdge = std::numeric_limits<std::size_t>::max();
  std::vector<double> dist(n, kInf);
  std::vector<std::size_t> via(n, kNoEdge);
  std::vector<bool> done(n, false);
  // (cost, node): the smaller node index wins ties, so the chain is deterministic.
  using Item = std::pair<double, int>;
  std::priority_queue<Item, std::vector<Item>, std::greater<Item>> queue;
  dist[static_cast<std::size_t>(from)] = 0.0;
  queue.emplace(0.0, from);
  while (!queue.empty()) {
    const auto [d, u] = queue.top();
    queue.pop();
    const auto uu = static_cast<std::size_t>(u);
    if (done[uu]) continue;
    done[uu] = true;
    if (u == to) break;
    for (std::size_t e : nodes_[uu].edges) {
      const ScanEdge& edge = edges_[e];
      if (!is_allowed(edge.type)) continue;
      const int v = edge.from == u ? edge.to : edge.from;
      const auto vv = static_cast<std::size_t>(v);
      if (done[vv]) continue;
      const double nd = d + edge.cost;
      if (nd < dist[vv]) {
        dist[vv] = nd;
        via[vv] = e;
        queue.emplace(nd, v);
      }
    }
  }
  if (!done[static_cast<std::size_t>(to)]) return std::nullopt;
  GraphPath path;
  path.cost = dist[static_cast<std::size_t>(to)];
  // Walk back from `to`, then compose front to back: T_from_to = T_n0_n1 · T_n1_n2 · ...
  for (int v = to; v != from;) {
    const std::size_t e = via[static_cast<std::size_t>(v)];
    path.nodes.push_back(v);
    path.edges.push_back(e);
    v = edges_[e].from == v ? edges_[e].to : edges_[e].from;
  }
  path.nodes.push_back(from);
  std::reverse(path.nodes.begin(), path.nodes.end());
  std::reverse(path.edges.begin(), path.edges.end());
  path.T_from_to = Transform::Identity();
  for (std::size_t k = 0; k < path.edges.size(); ++k)
    path.T_from_to = path.T_from_to * transform_from(edges_[path.edges[k]], path.nodes[k]);
  return path;
}

}  // namespace rescuemap
