#pragma once
// The scan graph (the thesis's SLAMGraph, SYSTEM.md §5): nodes hold scans
// (points in their own frame plus the current pose T_map_scan); typed edges hold
// the relative transform in both directions (out-edge T_from_to and in-edge
// T_to_from = T_from_to⁻¹), so scan A can be brought into B's frame and B into
// A's. Dijkstra over the edges finds the transform chain between any two scans.

#include <cstddef>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "rescuemap/core/point_cloud.hpp"
#include "rescuemap/core/transform.hpp"

namespace rescuemap {

// kLumLink: a pairwise registration of two overlapping scans made by the global
// relaxation (mapper_params.hpp, RelaxMapperParams), renewed every round.
enum class EdgeType { kOdometry, kPairwiseIcp, kMetascanIcp, kLoopClosure, kLumLink };
std::string edge_type_name(EdgeType type);  // "odometry", "pairwise", "metascan", "loop", "link"

struct ScanNode {
  int index = 0;
  PointCloud cloud;                           // points in the scan's own frame
  Transform T_map_scan = Transform::Identity();
  std::vector<std::size_t> edges;             // indices into ScanGraph::edges()
};

struct ScanEdge {
  int from = 0;
  int to = 0;
  EdgeType type = EdgeType::kOdometry;
  Transform T_from_to = Transform::Identity();  // p_from = T_from_to · p_to
  Transform T_to_from = Transform::Identity();  // its inverse, stored for the reverse direction
  double cost = 1.0;                            // Dijkstra weight, > 0 (e.g. 1, or the ICP RMSE)
  double information = 1.0;                     // weight in a pose-graph relaxation, > 0
  // The full 6x6 information of the measurement for the relaxation (pose_graph.hpp),
  // ordered (rotation, translation) in the "to" frame; information · I unless given.
  Eigen::Matrix<double, 6, 6> information_matrix = Eigen::Matrix<double, 6, 6>::Identity();
};

// A chain found by Dijkstra: the nodes visited and the composed transform.
struct GraphPath {
  std::vector<int> nodes;                       // from ... to
  std::vector<std::size_t> edges;               // edge indices, nodes.size() - 1 of them
  Transform T_from_to = Transform::Identity();  // composed along the chain: p_from = T · p_to
  double cost = 0.0;
};

class ScanGraph {
 public:
  // Adds a node; its index is num_nodes() before the call.
  int add_node(PointCloud cloud, const Transform& T_map_scan);
  // Adds an edge between existing nodes; throws InvalidArgument for unknown
  // nodes, a self-loop or a cost <= 0. Returns the edge index.
  std::size_t add_edge(int from, int to, EdgeType type, const Transform& T_from_to, double cost = 1.0,
                       double information = 1.0);
  // The same with a full information matrix (symmetric positive definite, finite);
  // `information` is then its trace / 6.
  std::size_t add_edge(int from, int to, EdgeType type, const Transform& T_from_to, double cost,
                       const Eigen::Matrix<double, 6, 6>& information_matrix);

  std::size_t num_nodes() const { return nodes_.size(); }
  std::size_t num_edges() const { return edges_.size(); }
  const ScanNode& node(int index) const;
  const std::vector<ScanEdge>& edges() const { return edges_; }
  void set_pose(int index, const Transform& T_map_scan);

  // A copy without the scans' points: the nodes keep index, pose and edge lists, the
  // edges stay as they are. What a relaxation reads, cheap enough to take per scan
  // (the mapper's loop correction runs on one beside the next scan, mapper.cpp).
  ScanGraph without_clouds() const;

  // The edge's transform seen from `from_node` (T_from_node_other).
  static const Transform& transform_from(const ScanEdge& edge, int from_node);

  // Cheapest chain from `from` to `to` (Dijkstra; ties broken by lower node
  // index, so the result is deterministic). nullopt when no chain exists.
  // An optional filter restricts the edge types used.
  std::optional<GraphPath> shortest_path(int from, int to) const;
  std::optional<GraphPath> shortest_path(int from, int to, const std::vector<EdgeType>& allowed) const;

 private:
  void check_node(int index, const char* what) const;
  std::vector<ScanNode> nodes_;
  std::vector<ScanEdge> edges_;
};

}  // namespace rescuemap
