// Generalized-ICP: the minimiser against a brute-force Gauss-Newton oracle and
// the closed-form minimisers, the covariance estimator, and GICP in the loop.

#include <cmath>
#include <numbers>
#include <random>
#include <vector>

#include <gtest/gtest.h>

#include "rescuemap/core/error.hpp"
#include "rescuemap/core/rotation.hpp"
#include "rescuemap/core/transform.hpp"
#include "rescuemap/icp/covariances.hpp"
#include "rescuemap/icp/icp.hpp"
#include "rescuemap/icp/minimizers/gicp.hpp"
#include "rescuemap/icp/minimizers/minimizer.hpp"
#include "rescuemap/search/kdtree.hpp"
#include "icp/planes_scene.hpp"

namespace rescuemap::gicp_tests {
namespace {

Eigen::Vector3d random_unit(std::mt19937_64& rng) {
  std::normal_distribution<double> n(0.0, 1.0);
  return Eigen::Vector3d(n(rng), n(rng), n(rng)).normalized();
}

// A Segal-regularised covariance: a random plane, eigenvalues (eps, 1, 1).
Eigen::Matrix3d random_plane_covariance(std::mt19937_64& rng, double eps) {
  const Eigen::Vector3d n = random_unit(rng);
  return eps * n * n.transpose() + (Eigen::Matrix3d::Identity() - n * n.transpose());
}

struct GicpPairs {
  std::vector<Eigen::Vector3d> m, d;
  std::vector<Eigen::Matrix3d> Cm, Cd;
};

GicpPairs make_pairs(std::mt19937_64& rng, const Transform& T, int n, double noise) {
  std::uniform_real_distribution<double> u(-5.0, 5.0);
  std::normal_distribution<double> g(0.0, noise);
  GicpPairs p;
  for (int i = 0; i < n; ++i) {
    const Eigen::Vector3d d(u(rng), u(rng), u(rng));
    p.d.push_back(d);
    p.m.push_back(T * d + (noise > 0 ? Eigen::Vector3d(g(rng), g(rng), g(rng)) : Eigen::Vector3d::Zero()));
    p.Cm.push_back(random_plane_covariance(rng, 1e-3));
    p.Cd.push_back(random_plane_covariance(rng, 1e-3));
  }
  return p;
}

// Our loop on fixed pairs: repeated single steps, each re-linearised at the
// current pose with Ω = (C_m + R C_d Rᵀ)⁻¹ (what icp() does per iteration).
Transform iterate_minimizer(const GicpPairs& p, const Transform& T0, int steps) {
  Transform T = T0;
  for (int k = 0; k < steps; ++k) {
    GicpStatistics s(Eigen::Vector3d(0.3, -0.2, 0.1));
    for (std::size_t i = 0; i < p.m.size(); ++i)
      s.add(p.m[i], T * p.d[i], gicp_information(p.Cm[i], p.Cd[i], T.linear()));
    const MinimizerResult r = minimize_gicp(s);
    EXPECT_TRUE(r.ok()) << r.failure;
    T = r.T * T;
  }
  return T;
}

// The frozen-information cost of Segal et al. eq. 2 at pose T, Ω taken at R_info.
double gicp_cost(const GicpPairs& p, const Transform& T, const Eigen::Matrix3d& R_info) {
  double c = 0.0;
  for (std::size_t i = 0; i < p.m.size(); ++i) {
    const Eigen::Vector3d e = T * p.d[i] - p.m[i];
    c += e.dot(gicp_information(p.Cm[i], p.Cd[i], R_info) * e);
  }
  return c;
}

// Brute-force oracle, written independently of GicpStatistics: Gauss-Newton
// with a central-difference Jacobian of the whitened residuals Lᵀe (Ω = L Lᵀ),
// right perturbation T·exp(x), Ω re-evaluated at each iterate's rotation.
Transform oracle_gauss_newton(const GicpPairs& p, const Transform& T0, int steps) {
  using Vec6 = Eigen::Matrix<double, 6, 1>;
  auto perturb = [](const Transform& T, const Vec6& x) {
    return T * make_transform(rotation_from_rotation_vector(x.head<3>()), x.tail<3>());
  };
  Transform T = T0;
  const std::size_t n = p.m.size();
  for (int k = 0; k < steps; ++k) {
    std::vector<Eigen::Matrix3d> Lt(n);
    for (std::size_t i = 0; i < n; ++i)
      Lt[i] = Eigen::LLT<Eigen::Matrix3d>(gicp_information(p.Cm[i], p.Cd[i], T.linear())).matrixL().transpose();
    auto residuals = [&](const Transform& X) {
      Eigen::VectorXd r(3 * n);
      for (std::size_t i = 0; i < n; ++i) r.segment<3>(3 * i) = Lt[i] * (X * p.d[i] - p.m[i]);
      return r;
    };
    const Eigen::VectorXd r0 = residuals(T);
    Eigen::MatrixXd J(3 * n, 6);
    const double h = 1e-6;
    for (int j = 0; j < 6; ++j) {
      Vec6 dx = Vec6::Zero();
      dx(j) = h;
      J.col(j) = (residuals(perturb(T, dx)) - residuals(perturb(T, -dx))) / (2.0 * h);
    }
    const Vec6 x = (J.transpose() * J).ldlt().solve(-J.transpose() * r0);
    T = perturb(T, x);
  }
  return T;
}

double pose_diff(const Transform& a, const Transform& b) { return (a.matrix() - b.matrix()).cwiseAbs().maxCoeff(); }

TEST(Gicp, NoiseFreePairsRecoverTheTruthLikeTheClosedFormMinimizers) {
  std::mt19937_64 rng(7);
  for (int trial = 0; trial < 5; ++trial) {
    const Transform T = make_transform(rotation_from_rotation_vector(0.3 * random_unit(rng)),
                                       Eigen::Vector3d(1.0, -0.5, 0.25) * (trial + 1) * 0.3);
    const GicpPairs p = make_pairs(rng, T, 200, 0.0);
    const Transform T_gicp = iterate_minimizer(p, Transform::Identity(), 8);
    EXPECT_LT(pose_diff(T_gicp, T), 1e-9) << trial;
    const MinimizerResult svd = minimize_pairs(MinimizerKind::kSvd, p.m, p.d);
    ASSERT_TRUE(svd.ok());
    EXPECT_LT(pose_diff(T_gicp, svd.T), 1e-9) << trial;
  }
}

TEST(Gicp, IdentityCovariancesGiveThePointToPointSolution) {
  // Ω = I/2 everywhere: GICP minimises Σ‖e‖², the closed-form problem, whose
  // Gauss-Newton iteration converges to the SVD answer on noisy pairs too.
  std::mt19937_64 rng(8);
  const Transform T = make_transform(rotation_from_rotation_vector(0.2 * random_unit(rng)), Eigen::Vector3d(0.4, 0.1, -0.3));
  GicpPairs p = make_pairs(rng, T, 300, 0.05);
  for (auto& c : p.Cm) c.setIdentity();
  for (auto& c : p.Cd) c.setIdentity();
  const Transform T_gicp = iterate_minimizer(p, Transform::Identity(), 15);
  const MinimizerResult svd = minimize_pairs(MinimizerKind::kSvd, p.m, p.d);
  ASSERT_TRUE(svd.ok());
  EXPECT_LT(pose_diff(T_gicp, svd.T), 1e-9);
}

TEST(Gicp, NoisyPairsMatchTheBruteForceGaussNewtonOracle) {
  std::mt19937_64 rng(9);
  for (int trial = 0; trial < 3; ++trial) {
    const Transform T = make_transform(rotation_from_rotation_vector(0.25 * random_unit(rng)),
                                       Eigen::Vector3d(0.3, -0.6, 0.2));
    const GicpPairs p = make_pairs(rng, T, 150, 0.03);
    const Transform ours = iterate_minimizer(p, Transform::Identity(), 30);
    const Transform oracle = oracle_gauss_newton(p, Transform::Identity(), 30);
    EXPECT_LT(pose_diff(ours, oracle), 1e-7) << trial;
    // The fixed point is a minimum of the cost with Ω frozen there: any small
    // perturbation raises it.
    const double c0 = gicp_cost(p, ours, ours.linear());
    for (int j = 0; j < 6; ++j) {
      for (double sgn : {-1.0, 1.0}) {
        Eigen::Matrix<double, 6, 1> x = Eigen::Matrix<double, 6, 1>::Zero();
        x(j) = sgn * 1e-4;
        const Transform Tp = ours * make_transform(rotation_from_rotation_vector(x.head<3>()), x.tail<3>());
        EXPECT_GT(gicp_cost(p, Tp, ours.linear()), c0) << trial << " dir " << j;
      }
    }
  }
}

TEST(Gicp, OneStepEqualsTheOraclesFirstStep) {
  std::mt19937_64 rng(10);
  const Transform T = make_transform(rotation_from_rotation_vector(0.1 * random_unit(rng)), Eigen::Vector3d(0.2, 0.1, 0.0));
  const GicpPairs p = make_pairs(rng, T, 100, 0.02);
  // A single Gauss-Newton step from the identity: both linearise the same
  // residuals at the same point (first order in the parametrisation).
  const Transform ours = iterate_minimizer(p, Transform::Identity(), 1);
  const Transform oracle = oracle_gauss_newton(p, Transform::Identity(), 1);
  // Left-about-c and right perturbations agree to first order in the step
  // (the step is ~0.1 rad: second-order terms ~1e-2).
  EXPECT_LT(pose_diff(ours, oracle), 3e-2);
  EXPECT_LT(pose_diff(iterate_minimizer(p, Transform::Identity(), 10), oracle_gauss_newton(p, Transform::Identity(), 10)),
            1e-7);
}

TEST(Gicp, TooFewOrNonFinitePairsAreReportedNotNaN) {
  std::vector<Eigen::Vector3d> m{{0, 0, 0}, {1, 0, 0}}, d = m;
  std::vector<Eigen::Matrix3d> C(2, Eigen::Matrix3d::Identity());
  EXPECT_EQ(minimize_gicp_pairs(m, d, C, C).status, MinimizerStatus::kTooFewPairs);
  std::vector<Eigen::Vector3d> m3{{0, 0, 0}, {1, 0, 0}, {2, 0, 0}, {3, 0, 0}}, d3 = m3;
  std::vector<Eigen::Matrix3d> C3(4, Eigen::Matrix3d::Identity());
  // Collinear pairs with isotropic covariances: rotation about the line is free.
  EXPECT_EQ(minimize_gicp_pairs(m3, d3, C3, C3).status, MinimizerStatus::kDegenerate);
  EXPECT_THROW(minimize_gicp_pairs(m3, d3, C, C3), InvalidArgument);
}

TEST(Covariances, PlanePointsGetEpsilonAlongTheNormalAndOneInThePlane) {
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<float> u(-1.0f, 1.0f);
  const Eigen::Vector3d n = Eigen::Vector3d(0.2, -0.3, 0.9).normalized();
  const Eigen::Vector3d a = n.unitOrthogonal(), b = n.cross(a);
  std::vector<Point3f> pts;
  for (int i = 0; i < 2000; ++i) pts.push_back((u(rng) * a + u(rng) * b).cast<float>());
  CovarianceParams cp;
  cp.epsilon = 1e-3;
  const std::vector<Covariance3f> c = estimate_covariances(pts, cp);
  ASSERT_EQ(c.size(), pts.size());
  for (std::size_t i = 0; i < pts.size(); i += 97) {
    const Eigen::Matrix3d C = c[i].cast<double>();
    EXPECT_NEAR(n.dot(C * n), 1e-3, 1e-5);
    EXPECT_NEAR(a.dot(C * a), 1.0, 1e-5);
    EXPECT_NEAR(b.dot(C * b), 1.0, 1e-5);
  }
  // Same with 3 threads: identical.
  cp.threads = 3;
  const std::vector<Covariance3f> c3 = estimate_covariances(pts, cp);
  for (std::size_t i = 0; i < pts.size(); ++i) ASSERT_EQ(c3[i], c[i]);
}

TEST(Covariances, CoincidentNeighboursGiveTheIdentityAndBadParamsThrow) {
  std::vector<Point3f> pts(50, Point3f(1.0f, 2.0f, 3.0f));
  const std::vector<Covariance3f> c = estimate_covariances(pts, CovarianceParams{});
  for (const auto& C : c) EXPECT_EQ(C, Covariance3f::Identity());
  CovarianceParams bad;
  bad.k = 2;
  EXPECT_THROW(estimate_covariances(pts, bad), InvalidArgument);
  bad = CovarianceParams{};
  bad.epsilon = 0.0;
  EXPECT_THROW(estimate_covariances(pts, bad), InvalidArgument);
}

using test_scenes::fill_planes_scene;
using Scene = test_scenes::PlanesScene;
void fill_scene(Scene& s, std::uint64_t seed, double scale) { fill_planes_scene(s, seed, scale); }

TEST(Gicp, InTheLoopCachedCovariancesAndThreadCountsGiveTheSamePose) {
  Scene s;
  fill_scene(s, 11, 1.0);
  IcpParams p;
  p.minimizer = MinimizerKind::kGicp;
  p.max_dist = 0.3;
  p.max_iterations = 60;
  RegistrationTarget t;
  t.index = &s.index;
  t.points = s.target;
  const IcpResult r = icp(t, s.source, Transform::Identity(), p);
  EXPECT_TRUE(r.converged) << r.failure;
  EXPECT_LT(rotation_angle(r.T_target_source.inverse() * s.T_true) * 180.0 / std::numbers::pi, 0.1);
  EXPECT_LT((r.T_target_source.translation() - s.T_true.translation()).norm(), 0.003);
  // Caller-cached covariances of both clouds: the same pose bit for bit.
  const std::vector<Covariance3f> tc = estimate_covariances(s.target, s.index, p.covariance);
  const std::vector<Covariance3f> sc = estimate_covariances(s.source, p.covariance);
  t.covariances = tc;
  const IcpResult cached = icp(t, s.source, sc, Transform::Identity(), p);
  EXPECT_EQ(cached.T_target_source.matrix(), r.T_target_source.matrix());
  p.threads = 3;
  const IcpResult threaded = icp(t, s.source, sc, Transform::Identity(), p);
  EXPECT_EQ(threaded.T_target_source.matrix(), r.T_target_source.matrix());
  EXPECT_EQ(threaded.iterations, r.iterations);
}

TEST(Gicp, WrongSizedCovariancesAreRejected) {
  Scene s;
  fill_scene(s, 12, 1.0);
  IcpParams p;
  p.minimizer = MinimizerKind::kGicp;
  RegistrationTarget t;
  t.index = &s.index;
  t.points = s.target;
  const std::vector<Covariance3f> few(10, Covariance3f::Identity());
  t.covariances = few;
  EXPECT_THROW(icp(t, s.source, Transform::Identity(), p), InvalidArgument);
  t.covariances = {};
  EXPECT_THROW(icp(t, s.source, few, Transform::Identity(), p), InvalidArgument);
}

}  // namespace
}  // namespace rescuemap::gicp_tests
