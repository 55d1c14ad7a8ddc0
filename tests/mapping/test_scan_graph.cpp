#include <algorithm>
#include <cmath>
#include <random>

#include <gtest/gtest.h>

#include "rescuemap/core/error.hpp"
#include "rescuemap/core/rotation.hpp"
#include "rescuemap/mapping/scan_graph.hpp"

namespace rescuemap {
namespace {

Transform random_pose(std::mt19937& rng) {
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  return make_transform(rotation_from_rotation_vector(Eigen::Vector3d(u(rng), u(rng), u(rng)) * 1.5),
                        Eigen::Vector3d(u(rng), u(rng), u(rng)) * 10.0);
}

double max_abs_diff(const Transform& a, const Transform& b) {
  // A plain loop: Eigen's vectorised maxCoeff on 4x4 doubles trips a GCC 12 AVX-512 false warning.
  double m = 0.0;
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c) m = std::max(m, std::abs(a.matrix()(r, c) - b.matrix()(r, c)));
  return m;
}

void expect_near(const Transform& a, const Transform& b, double tol) {
  EXPECT_LT(max_abs_diff(a, b), tol) << a.matrix() << "\nvs\n" << b.matrix();
}

// A graph whose edges are consistent with random absolute poses.
struct Fixture {
  ScanGraph g;
  std::vector<Transform> T;
  explicit Fixture(int n, unsigned seed) {
    std::mt19937 rng(seed);
    for (int i = 0; i < n; ++i) {
      T.push_back(random_pose(rng));
      g.add_node(PointCloud{}, T.back());
    }
  }
  Transform rel(int a, int b) const { return T[a].inverse() * T[b]; }  // T_a_b
};

TEST(ScanGraph, ForwardAndBackwardAreInverse) {
  Fixture f(2, 1);
  f.g.add_edge(0, 1, EdgeType::kPairwiseIcp, f.rel(0, 1));
  const auto ab = f.g.shortest_path(0, 1);
  const auto ba = f.g.shortest_path(1, 0);
  ASSERT_TRUE(ab && ba);
  expect_near(ab->T_from_to, ba->T_from_to.inverse(), 1e-12);
  expect_near(ab->T_from_to, f.rel(0, 1), 1e-12);
  EXPECT_EQ(ab->nodes, (std::vector<int>{0, 1}));
  EXPECT_EQ(ba->nodes, (std::vector<int>{1, 0}));
}

TEST(ScanGraph, ChainsComposeThroughSeveralNodes) {
  Fixture f(6, 2);
  // A chain 0-1-2-3-4 with edges stored in mixed directions, plus a node 5 hanging off 2.
  f.g.add_edge(0, 1, EdgeType::kOdometry, f.rel(0, 1));
  f.g.add_edge(2, 1, EdgeType::kPairwiseIcp, f.rel(2, 1));
  f.g.add_edge(2, 3, EdgeType::kMetascanIcp, f.rel(2, 3));
  f.g.add_edge(4, 3, EdgeType::kPairwiseIcp, f.rel(4, 3));
  f.g.add_edge(5, 2, EdgeType::kLoopClosure, f.rel(5, 2));
  for (int a = 0; a < 6; ++a)
    for (int b = 0; b < 6; ++b) {
      const auto p = f.g.shortest_path(a, b);
      ASSERT_TRUE(p) << a << "->" << b;
      expect_near(p->T_from_to, f.rel(a, b), 1e-9);
      EXPECT_EQ(p->nodes.front(), a);
      EXPECT_EQ(p->nodes.back(), b);
      EXPECT_EQ(p->edges.size() + 1, p->nodes.size());
    }
  const auto p = f.g.shortest_path(0, 4);
  EXPECT_EQ(p->nodes, (std::vector<int>{0, 1, 2, 3, 4}));
  EXPECT_DOUBLE_EQ(p->cost, 4.0);
}

TEST(ScanGraph, DijkstraPrefersCheapEdgesAndHonoursTypeFilter) {
  Fixture f(4, 3);
  f.g.add_edge(0, 1, EdgeType::kPairwiseIcp, f.rel(0, 1), 1.0);
  f.g.add_edge(1, 2, EdgeType::kPairwiseIcp, f.rel(1, 2), 1.0);
  f.g.add_edge(2, 3, EdgeType::kPairwiseIcp, f.rel(2, 3), 1.0);
  f.g.add_edge(0, 3, EdgeType::kOdometry, f.rel(0, 3), 5.0);   // direct but expensive
  auto p = f.g.shortest_path(0, 3);
  EXPECT_EQ(p->nodes, (std::vector<int>{0, 1, 2, 3}));
  f.g.add_edge(3, 0, EdgeType::kLoopClosure, f.rel(3, 0), 0.5);  // now the cheapest
  p = f.g.shortest_path(0, 3);
  EXPECT_EQ(p->nodes, (std::vector<int>{0, 3}));
  expect_near(p->T_from_to, f.rel(0, 3), 1e-9);
  p = f.g.shortest_path(0, 3, {EdgeType::kOdometry});
  ASSERT_TRUE(p);
  EXPECT_EQ(p->edges.size(), 1u);
  EXPECT_EQ(f.g.edges()[p->edges[0]].type, EdgeType::kOdometry);
  EXPECT_FALSE(f.g.shortest_path(0, 2, {EdgeType::kOdometry}).has_value());
}

TEST(ScanGraph, DisconnectedScansHaveNoPath) {
  Fixture f(4, 4);
  f.g.add_edge(0, 1, EdgeType::kPairwiseIcp, f.rel(0, 1));
  f.g.add_edge(2, 3, EdgeType::kPairwiseIcp, f.rel(2, 3));
  EXPECT_FALSE(f.g.shortest_path(0, 3).has_value());
  EXPECT_FALSE(f.g.shortest_path(3, 1).has_value());
  const auto self = f.g.shortest_path(2, 2);
  ASSERT_TRUE(self);
  EXPECT_LT(max_abs_diff(self->T_from_to, Transform::Identity()), 1e-15);
}

TEST(ScanGraph, BadEdgesAreRefused) {
  Fixture f(2, 5);
  EXPECT_THROW(f.g.add_edge(0, 0, EdgeType::kOdometry, Transform::Identity()), InvalidArgument);
  EXPECT_THROW(f.g.add_edge(0, 7, EdgeType::kOdometry, Transform::Identity()), InvalidArgument);
  EXPECT_THROW(f.g.add_edge(0, 1, EdgeType::kOdometry, Transform::Identity(), 0.0), InvalidArgument);
  EXPECT_THROW(f.g.shortest_path(0, -1), InvalidArgument);
  EXPECT_EQ(edge_type_name(EdgeType::kLoopClosure), "loop");
}

// The copy a loop correction relaxes beside the mapper: every pose, edge and path of the
// original, none of the points, and independent of it afterwards.
TEST(ScanGraph, ACopyWithoutCloudsKeepsPosesEdgesAndPaths) {
  ScanGraph g;
  std::mt19937 rng(9);
  std::vector<Transform> T;
  for (int i = 0; i < 4; ++i) {
    PointCloud c;
    c.points.assign(static_cast<std::size_t>(100 + i), Point3f(1.0f, 2.0f, 3.0f));
    T.push_back(random_pose(rng));
    g.add_node(std::move(c), T.back());
  }
  Eigen::Matrix<double, 6, 6> info = Eigen::Matrix<double, 6, 6>::Identity();
  info(0, 0) = 7.0;
  g.add_edge(0, 1, EdgeType::kPairwiseIcp, T[0].inverse() * T[1], 1.0, info);
  g.add_edge(1, 2, EdgeType::kOdometry, T[1].inverse() * T[2], 10.0);
  g.add_edge(2, 3, EdgeType::kLoopClosure, T[2].inverse() * T[3]);
  ScanGraph c = g.without_clouds();
  ASSERT_EQ(c.num_nodes(), g.num_nodes());
  ASSERT_EQ(c.num_edges(), g.num_edges());
  for (int i = 0; i < 4; ++i) {
    EXPECT_TRUE(c.node(i).cloud.points.empty());
    EXPECT_EQ(g.node(i).cloud.points.size(), static_cast<std::size_t>(100 + i));
    EXPECT_EQ(c.node(i).T_map_scan.matrix(), g.node(i).T_map_scan.matrix());
    EXPECT_EQ(c.node(i).edges, g.node(i).edges);
  }
  for (std::size_t k = 0; k < g.num_edges(); ++k) {
    EXPECT_EQ(c.edges()[k].type, g.edges()[k].type);
    EXPECT_EQ(c.edges()[k].T_from_to.matrix(), g.edges()[k].T_from_to.matrix());
    EXPECT_EQ(c.edges()[k].information_matrix, g.edges()[k].information_matrix);
    EXPECT_EQ(c.edges()[k].cost, g.edges()[k].cost);
  }
  const auto pg = g.shortest_path(0, 3), pc = c.shortest_path(0, 3);
  ASSERT_TRUE(pg && pc);
  EXPECT_EQ(pg->nodes, pc->nodes);
  EXPECT_EQ(pg->T_from_to.matrix(), pc->T_from_to.matrix());
  // Independent: what changes in the copy stays there.
  c.set_pose(2, Transform::Identity());
  c.add_edge(0, 3, EdgeType::kLoopClosure, Transform::Identity());
  EXPECT_EQ(g.node(2).T_map_scan.matrix(), T[2].matrix());
  EXPECT_EQ(g.num_edges(), 3u);
}

}  // namespace
}  // namespace rescuemap
