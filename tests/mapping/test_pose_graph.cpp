// Global relaxation (pose_graph.hpp): synthetic graphs with known poses.

#include <cmath>
#include <random>
#include <vector>

#include <gtest/gtest.h>

#include "rescuemap/core/error.hpp"
#include "rescuemap/core/rotation.hpp"
#include "rescuemap/mapping/pose_graph.hpp"

namespace rescuemap {
namespace {

using Matrix6d = Eigen::Matrix<double, 6, 6>;

// A loop of n poses in 6D: a circle of radius 5 m with pitch/roll wobble and a height bump.
std::vector<Transform> loop_truth(int n) {
  std::vector<Transform> poses;
  for (int k = 0; k < n; ++k) {
    const double a = 2.0 * M_PI * k / n;
    const Eigen::Matrix3d R = rotation_from_rpy(0.05 * std::sin(3 * a), 0.04 * std::cos(2 * a), a + M_PI / 2);
    poses.push_back(make_transform(R, Eigen::Vector3d(5 * std::cos(a), 5 * std::sin(a), 0.3 * std::sin(a))));
  }
  return poses;
}

Transform noise(std::mt19937& rng, double rot_rad, double trans_m) {
  std::normal_distribution<double> g(0.0, 1.0);
  return make_transform(rotation_from_rotation_vector(Eigen::Vector3d(g(rng), g(rng), g(rng)) * rot_rad),
                        Eigen::Vector3d(g(rng), g(rng), g(rng)) * trans_m);
}

double max_pose_error_m(const std::vector<Transform>& a, const std::vector<Transform>& b) {
  double m = 0.0;
  for (std::size_t i = 0; i < a.size(); ++i) m = std::max(m, translation_norm(a[i].inverse() * b[i]));
  return m;
}
double max_pose_error_deg(const std::vector<Transform>& a, const std::vector<Transform>& b) {
  double m = 0.0;
  for (std::size_t i = 0; i < a.size(); ++i) m = std::max(m, rotation_angle(a[i].inverse() * b[i]) * 180 / M_PI);
  return m;
}

// The analytic Jacobians of the residual against central differences of the exact
// residual, for consistent edges (the optimum), edges a few degrees off, and residual
// rotations up to 2.9 rad (where the series and the half-turn fallback hand over).
TEST(PoseGraph, AnalyticEdgeJacobiansMatchCentralDifferences) {
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  const double kStep = 1e-6;
  int checked = 0;
  for (double residual_rad : {0.0, 1e-6, 0.05, 0.5, 1.5, 2.9}) {
    for (int trial = 0; trial < 20; ++trial) {
      const Transform Ti = make_transform(rotation_from_rotation_vector(Eigen::Vector3d(u(rng), u(rng), u(rng)) * 2.0),
                                          Eigen::Vector3d(u(rng), u(rng), u(rng)) * 20.0);
      const Transform Tj = make_transform(rotation_from_rotation_vector(Eigen::Vector3d(u(rng), u(rng), u(rng)) * 2.0),
                                          Eigen::Vector3d(u(rng), u(rng), u(rng)) * 20.0);
      const Eigen::Vector3d axis = Eigen::Vector3d(u(rng), u(rng), u(rng)).normalized();
      ScanEdge e;
      // Z = T_i⁻¹ T_j · (a residual of the given angle and up to 0.3 m).
      e.T_from_to = Ti.inverse() * Tj *
                    make_transform(rotation_from_rotation_vector(axis * residual_rad),
                                   Eigen::Vector3d(u(rng), u(rng), u(rng)) * 0.3 * (residual_rad > 0.0 ? 1.0 : 0.0));
      e.T_to_from = e.T_from_to.inverse();
      Matrix6d Ji, Jj;
      EXPECT_EQ(edge_jacobians(e, Ti, Tj, Ji, Jj), edge_residual(e, Ti, Tj));
      Matrix6d Ni, Nj;
      auto perturb = [](const Transform& T, const Eigen::Matrix<double, 6, 1>& d) {
        return make_transform(T.linear() * rotation_from_rotation_vector(d.head<3>()), T.translation() + T.linear() * d.tail<3>());
      };
      for (int c = 0; c < 6; ++c) {
        Eigen::Matrix<double, 6, 1> d = Eigen::Matrix<double, 6, 1>::Zero();
        d[c] = kStep;
        Ni.col(c) = (edge_residual(e, perturb(Ti, d), Tj) - edge_residual(e, perturb(Ti, -d), Tj)) / (2 * kStep);
        Nj.col(c) = (edge_residual(e, Ti, perturb(Tj, d)) - edge_residual(e, Ti, perturb(Tj, -d))) / (2 * kStep);
      }
      // The lever arm (up to ~35 m) scales the translation rows' rounding error.
      EXPECT_LT((Ji - Ni).cwiseAbs().maxCoeff(), 2e-6) << "residual " << residual_rad << " rad, trial " << trial;
      EXPECT_LT((Jj - Nj).cwiseAbs().maxCoeff(), 2e-6) << "residual " << residual_rad << " rad, trial " << trial;
      ++checked;
    }
  }
  EXPECT_EQ(checked, 120);
}

TEST(PoseGraph, ExactEdgesFromNoisyStartConvergeToTheTruth) {
  const std::vector<Transform> truth = loop_truth(12);
  std::mt19937 rng(5);
  ScanGraph g;
  for (std::size_t k = 0; k < truth.size(); ++k)
    g.add_node({}, k == 0 ? truth[0] : truth[k] * noise(rng, 0.05, 0.3));  // start 3° / 0.3 m off
  for (int k = 0; k + 1 < 12; ++k) g.add_edge(k, k + 1, EdgeType::kOdometry, truth[k].inverse() * truth[k + 1]);
  g.add_edge(0, 11, EdgeType::kLoopClosure, truth[0].inverse() * truth[11]);
  const RelaxResult r = relax_pose_graph(g, RelaxParams{});
  EXPECT_TRUE(r.converged);
  EXPECT_GT(r.initial_error, 1e-2);
  EXPECT_LT(r.final_error, 1e-16);
  EXPECT_LT(max_pose_error_m(truth, r.poses), 1e-7);
  EXPECT_LT(max_pose_error_deg(truth, r.poses), 1e-6);
  EXPECT_EQ(r.poses[0].matrix(), truth[0].matrix());
}

TEST(PoseGraph, NoisyOdometryWithALoopEdgeIsPulledToTheTruth) {
  // Dead reckoning from noisy odometry drifts; one stiff loop edge (truth, as a
  // confident loop-closure registration would give) closes the loop and the
  // relaxation spreads the error, so every pose ends far closer to the truth.
  const int n = 20;
  const std::vector<Transform> truth = loop_truth(n);
  std::mt19937 rng(11);
  ScanGraph g;
  std::vector<Transform> odo{truth[0]};
  std::vector<Transform> meas;
  for (int k = 0; k + 1 < n; ++k) {
    meas.push_back(truth[k].inverse() * truth[k + 1] * noise(rng, 0.01, 0.03));
    odo.push_back(odo.back() * meas.back());
  }
  for (int k = 0; k < n; ++k) g.add_node({}, odo[static_cast<std::size_t>(k)]);
  for (int k = 0; k + 1 < n; ++k)
    g.add_edge(k, k + 1, EdgeType::kOdometry, meas[static_cast<std::size_t>(k)], 1.0, 1.0 / (0.03 * 0.03));
  g.add_edge(0, n - 1, EdgeType::kLoopClosure, truth[0].inverse() * truth[n - 1], 1.0, 1e6);
  const double before = max_pose_error_m(truth, odo);
  const RelaxResult r = relax_pose_graph(g, RelaxParams{});
  EXPECT_TRUE(r.converged);
  EXPECT_LT(r.final_error, r.initial_error);
  const double after = max_pose_error_m(truth, r.poses);
  EXPECT_GT(before, 0.3) << "the synthetic drift should be noticeable";
  EXPECT_LT(after, 0.35 * before) << "before " << before << " after " << after;
  // The loop edge now holds: the last pose sits where the loop measurement puts it.
  EXPECT_LT(translation_norm(truth[static_cast<std::size_t>(n - 1)].inverse() * r.poses.back()), 0.01);
  EXPECT_EQ(r.poses[0].matrix(), truth[0].matrix());  // first node fixed
}

TEST(PoseGraph, ConsistentGraphStaysPut) {
  const std::vector<Transform> truth = loop_truth(8);
  ScanGraph g;
  for (const Transform& T : truth) g.add_node({}, T);
  for (int k = 0; k + 1 < 8; ++k) g.add_edge(k, k + 1, EdgeType::kPairwiseIcp, truth[k].inverse() * truth[k + 1]);
  g.add_edge(2, 7, EdgeType::kLoopClosure, truth[2].inverse() * truth[7]);
  const RelaxResult r = relax_pose_graph(g, RelaxParams{});
  EXPECT_TRUE(r.converged);
  EXPECT_LT(r.initial_error, 1e-20);
  EXPECT_LT(max_pose_error_m(truth, r.poses), 1e-9);
  EXPECT_LT(max_pose_error_deg(truth, r.poses), 1e-8);
}

TEST(PoseGraph, TheFixedNodeIsHeldAndUnreachableNodesKeepTheirPose) {
  const std::vector<Transform> truth = loop_truth(6);
  std::mt19937 rng(3);
  ScanGraph g;
  for (const Transform& T : truth) g.add_node({}, T * noise(rng, 0.05, 0.2));
  const Transform lonely = truth[0] * noise(rng, 0.3, 1.0);
  g.add_node({}, lonely);  // node 6: no edges
  for (int k = 0; k + 1 < 6; ++k) g.add_edge(k, k + 1, EdgeType::kOdometry, truth[k].inverse() * truth[k + 1]);
  RelaxParams p;
  p.fixed = 3;
  const RelaxResult r = relax_pose_graph(g, p);
  EXPECT_EQ(r.poses[3].matrix(), g.node(3).T_map_scan.matrix());
  EXPECT_EQ(r.poses[6].matrix(), lonely.matrix());
  // The others are placed relative to node 3 by the exact edges.
  for (int k = 0; k < 6; ++k) {
    const Transform want = g.node(3).T_map_scan * truth[3].inverse() * truth[static_cast<std::size_t>(k)];
    EXPECT_LT(translation_norm(want.inverse() * r.poses[static_cast<std::size_t>(k)]), 1e-7) << k;
  }
}

TEST(PoseGraph, InformationMatrixWeighsEdges) {
  // Two contradicting measurements of one relative pose: the optimum is their
  // information-weighted mean, per axis (translation x trusts edge A, y edge B).
  ScanGraph g;
  g.add_node({}, Transform::Identity());
  g.add_node({}, Transform::Identity());
  Matrix6d wa = Matrix6d::Identity(), wb = Matrix6d::Identity();
  wa(3, 3) = 9.0;  // x: A is 9x stiffer
  wb(4, 4) = 9.0;  // y: B is 9x stiffer
  g.add_edge(0, 1, EdgeType::kPairwiseIcp, make_transform(Eigen::Matrix3d::Identity(), {1.0, 1.0, 0}), 1.0, wa);
  g.add_edge(0, 1, EdgeType::kLoopClosure, make_transform(Eigen::Matrix3d::Identity(), {0.0, 0.0, 0}), 1.0, wb);
  const RelaxResult r = relax_pose_graph(g, RelaxParams{});
  EXPECT_NEAR(r.poses[1].translation().x(), 0.9, 1e-9);
  EXPECT_NEAR(r.poses[1].translation().y(), 0.1, 1e-9);
  EXPECT_THROW(g.add_edge(0, 1, EdgeType::kOdometry, Transform::Identity(), 1.0, Matrix6d(-Matrix6d::Identity())),
               InvalidArgument);
}

TEST(PoseGraph, IcpInformationFromPointPairs) {
  // Points on a line along x constrain neither x-translation nor rotation about x.
  std::vector<Point3f> line;
  for (int k = -10; k <= 10; ++k) line.emplace_back(0.1f * k, 0.0f, 0.0f);
  const Matrix6d H = icp_information(line, 0.01);
  const double n_over_s2 = 21.0 / 1e-4;                     // 21 points, σ = 1 cm
  EXPECT_NEAR(H(4, 4) / n_over_s2, 1.0, 1e-6);              // y translation: n / σ²
  EXPECT_NEAR(H(3, 3) / n_over_s2, 1.0, 1e-6);              // point-to-point pairs fix x along the line too
  EXPECT_LT(H(0, 0), 1e-6 * H(4, 4));                       // rotation about the line: unconstrained (ridge only)
  EXPECT_NEAR(H(2, 2) / (7.7 / 1e-4), 1.0, 1e-6);           // rotation about z: Σ x² / σ² (lever arms)
  EXPECT_NEAR(H(1, 5) / H(2, 2), -1.0 * 0.0, 1e-9);         // symmetric line: no rotation/translation coupling
  EXPECT_TRUE(H.isApprox(H.transpose(), 1e-12));
  // Scaling and the σ floor.
  EXPECT_NEAR(icp_information(line, 0.02)(4, 4) / (H(4, 4) / 4), 1.0, 1e-6);
  EXPECT_NEAR(icp_information(line, 0.0)(4, 4) / (21.0 / 1e-6), 1.0, 1e-6);
  EXPECT_NEAR(icp_information(line, 0.01, 0.5)(4, 4) / (H(4, 4) / 2), 1.0, 1e-6);
  // An off-centre point couples rotation and translation: J = [−[p]×, I] for p = (1, 0, 0)
  // gives ∂(y)/∂ω_z = 1, so H(2, 4) = 1/σ² (before the tiny ridge).
  const std::vector<Point3f> one{Point3f(1, 0, 0)};
  EXPECT_NEAR(icp_information(one, 1.0)(2, 4), 1.0, 1e-6);
  EXPECT_NEAR(icp_information(one, 1.0)(1, 5), -1.0, 1e-6);
}

TEST(PoseGraph, ParametersAreRefused) {
  ScanGraph g;
  g.add_node({}, Transform::Identity());
  RelaxParams p;
  p.fixed = 1;
  EXPECT_THROW(relax_pose_graph(g, p), InvalidArgument);
  p.fixed = -1;
  EXPECT_THROW(relax_pose_graph(g, p), InvalidArgument);
  p = RelaxParams{};
  p.max_iterations = 0;
  EXPECT_THROW(relax_pose_graph(g, p), InvalidArgument);
  const RelaxResult r = relax_pose_graph(g, RelaxParams{});  // one node, no edges: nothing to do
  EXPECT_TRUE(r.converged);
  EXPECT_EQ(r.poses.size(), 1u);
}

}  // namespace
}  // namespace rescuemap
