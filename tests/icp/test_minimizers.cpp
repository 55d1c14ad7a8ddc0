// Closed-form minimisers on synthetic pairs with a known transform.

#include <array>
#include <cmath>
#include <numbers>
#include <random>
#include <vector>

#include <gtest/gtest.h>

#include "rescuemap/core/error.hpp"
#include "rescuemap/core/rotation.hpp"
#include "rescuemap/core/transform.hpp"
#include "rescuemap/icp/minimizers/minimizer.hpp"
#include "rescuemap/icp/minimizers/point_to_plane.hpp"

namespace rescuemap {
namespace {

constexpr std::array<MinimizerKind, 4> kPointKinds{MinimizerKind::kSvd, MinimizerKind::kHornOrthonormal,
                                                   MinimizerKind::kHornQuaternion, MinimizerKind::kDualQuaternion};

Eigen::Vector3d random_unit(std::mt19937_64& rng) {
  std::normal_distribution<double> n(0.0, 1.0);
  Eigen::Vector3d v(n(rng), n(rng), n(rng));
  return v.normalized();
}

// Rotation angle in [0, max_angle], random axis; translation norm up to max_t.
Transform random_transform(std::mt19937_64& rng, double max_angle, double max_t) {
  std::uniform_real_distribution<double> u(0.0, 1.0);
  const double angle = max_angle * u(rng);
  return make_transform(rotation_from_rotation_vector(angle * random_unit(rng)), max_t * u(rng) * random_unit(rng));
}

double pose_diff(const Transform& a, const Transform& b) {
  return (a.matrix() - b.matrix()).cwiseAbs().maxCoeff();
}

struct Pairs {
  std::vector<Eigen::Vector3d> m, d;
  std::vector<double> w;
};

Pairs make_pairs(std::mt19937_64& rng, const Transform& T, int n, double noise, double extent = 10.0) {
  std::uniform_real_distribution<double> u(-extent, extent);
  std::normal_distribution<double> g(0.0, noise);
  std::uniform_real_distribution<double> uw(0.1, 2.0);
  Pairs p;
  for (int i = 0; i < n; ++i) {
    const Eigen::Vector3d d(u(rng), u(rng), u(rng));
    p.d.push_back(d);
    p.m.push_back(T * d + (noise > 0 ? Eigen::Vector3d(g(rng), g(rng), g(rng)) : Eigen::Vector3d::Zero()));
    p.w.push_back(uw(rng));
  }
  return p;
}

TEST(Minimizers, NoiseFreeRecoverTruthTo1e9) {
  std::mt19937_64 rng(42);
  for (int trial = 0; trial < 200; ++trial) {
    const Transform T = random_transform(rng, std::numbers::pi, 100.0);
    const Pairs p = make_pairs(rng, T, 50, 0.0);
    for (MinimizerKind k : kPointKinds) {
      const MinimizerResult r = minimize_pairs(k, p.m, p.d, p.w);
      ASSERT_TRUE(r.ok()) << minimizer_name(k) << ": " << r.failure;
      EXPECT_LT(pose_diff(r.T, T), 1e-9) << minimizer_name(k) << " trial " << trial;
    }
  }
}

TEST(Minimizers, Exactly180Degrees) {
  std::mt19937_64 rng(7);
  const std::array<Eigen::Vector3d, 4> axes{Eigen::Vector3d::UnitX(), Eigen::Vector3d::UnitY(),
                                            Eigen::Vector3d::UnitZ(), Eigen::Vector3d(1, 2, -3).normalized()};
  for (const Eigen::Vector3d& axis : axes) {
    const Transform T = make_transform(Eigen::AngleAxisd(std::numbers::pi, axis).toRotationMatrix(),
                                       Eigen::Vector3d(100.0, -30.0, 5.0));
    const Pairs p = make_pairs(rng, T, 20, 0.0);
    for (MinimizerKind k : kPointKinds) {
      const MinimizerResult r = minimize_pairs(k, p.m, p.d);
      ASSERT_TRUE(r.ok()) << minimizer_name(k) << ": " << r.failure;
      EXPECT_LT(pose_diff(r.T, T), 1e-9) << minimizer_name(k);
      EXPECT_NEAR(rotation_angle(r.T), std::numbers::pi, 1e-9);
    }
  }
}

TEST(Minimizers, NoisyPairsAgreeWithEachOther) {
  std::mt19937_64 rng(1234);
  for (int trial = 0; trial < 100; ++trial) {
    const Transform T = random_transform(rng, std::numbers::pi, 100.0);
    const Pairs p = make_pairs(rng, T, 200, 0.05);
    const MinimizerResult ref = minimize_pairs(MinimizerKind::kSvd, p.m, p.d, p.w);
    ASSERT_TRUE(ref.ok());
    EXPECT_LT(rotation_angle(ref.T.inverse() * T), 0.01);
    for (MinimizerKind k : kPointKinds) {
      const MinimizerResult r = minimize_pairs(k, p.m, p.d, p.w);
      ASSERT_TRUE(r.ok()) << minimizer_name(k);
      EXPECT_LT(pose_diff(r.T, ref.T), 1e-6) << minimizer_name(k) << " trial " << trial;
    }
  }
}

// The optimum really is a minimum: small perturbations of the result never lower the cost.
TEST(Minimizers, ResultIsLocalMinimumOfWeightedCost) {
  std::mt19937_64 rng(99);
  const Transform T = random_transform(rng, 2.0, 5.0);
  const Pairs p = make_pairs(rng, T, 100, 0.2);
  auto cost = [&](const Transform& X) {
    double c = 0;
    for (std::size_t i = 0; i < p.m.size(); ++i) c += p.w[i] * (p.m[i] - X * p.d[i]).squaredNorm();
    return c;
  };
  for (MinimizerKind k : kPointKinds) {
    const MinimizerResult r = minimize_pairs(k, p.m, p.d, p.w);
    ASSERT_TRUE(r.ok());
    const double c0 = cost(r.T);
    for (int j = 0; j < 20; ++j) {
      const Transform dT = random_transform(rng, 1e-3, 1e-3);
      EXPECT_GE(cost(dT * r.T), c0 - 1e-9) << minimizer_name(k);
    }
  }
}

// Coplanar data: Arun's reflection case and Horn's rank-2 case.
TEST(Minimizers, CoplanarPointsGiveProperRotation) {
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> u(-5, 5);
  for (int trial = 0; trial < 50; ++trial) {
    const Transform T = random_transform(rng, std::numbers::pi, 20.0);
    Pairs p;
    for (int i = 0; i < 30; ++i) {
      const Eigen::Vector3d d(u(rng), u(rng), 0.0);
      p.d.push_back(d);
      p.m.push_back(T * d);
    }
    for (MinimizerKind k : kPointKinds) {
      const MinimizerResult r = minimize_pairs(k, p.m, p.d);
      ASSERT_TRUE(r.ok()) << minimizer_name(k) << ": " << r.failure;
      EXPECT_NEAR(r.T.linear().determinant(), 1.0, 1e-12);
      EXPECT_LT(pose_diff(r.T, T), 1e-9) << minimizer_name(k);
    }
  }
}

// Reflected data (det M < 0): every minimiser still returns a proper rotation, the same one.
TEST(Minimizers, ReflectedDataStillProperRotation) {
  std::mt19937_64 rng(11);
  const Pairs p0 = make_pairs(rng, Transform::Identity(), 40, 0.0);
  Pairs p = p0;
  for (auto& m : p.m) m.x() = -m.x();
  const MinimizerResult ref = minimize_pairs(MinimizerKind::kSvd, p.m, p.d);
  ASSERT_TRUE(ref.ok());
  for (MinimizerKind k : kPointKinds) {
    const MinimizerResult r = minimize_pairs(k, p.m, p.d);
    ASSERT_TRUE(r.ok());
    EXPECT_NEAR(r.T.linear().determinant(), 1.0, 1e-12) << minimizer_name(k);
    EXPECT_LT(pose_diff(r.T, ref.T), 1e-6) << minimizer_name(k);
  }
}

TEST(Minimizers, DegenerateInputIsReportedNotNaN) {
  std::vector<Eigen::Vector3d> m{{0, 0, 0}, {1, 0, 0}}, d{{0, 0, 0}, {1, 0, 0}};
  for (MinimizerKind k : kPointKinds) {
    MinimizerResult r = minimize_pairs(k, m, d);
    EXPECT_EQ(r.status, MinimizerStatus::kTooFewPairs) << minimizer_name(k);
    EXPECT_FALSE(r.failure.empty());
    EXPECT_TRUE(r.T.matrix().allFinite());
  }
  // Collinear.
  std::vector<Eigen::Vector3d> mc, dc;
  for (int i = 0; i < 10; ++i) {
    dc.emplace_back(i, 2.0 * i, -i);
    mc.emplace_back(i + 1.0, 2.0 * i, -i);
  }
  for (MinimizerKind k : kPointKinds) {
    const MinimizerResult r = minimize_pairs(k, mc, dc);
    EXPECT_EQ(r.status, MinimizerStatus::kDegenerate) << minimizer_name(k);
    EXPECT_TRUE(r.T.matrix().allFinite());
  }
  // Coincident points.
  std::vector<Eigen::Vector3d> same(5, Eigen::Vector3d(1, 2, 3));
  for (MinimizerKind k : kPointKinds) EXPECT_EQ(minimize_pairs(k, same, same).status, MinimizerStatus::kDegenerate);
  // Zero weights.
  std::mt19937_64 rng(3);
  const Pairs p = make_pairs(rng, Transform::Identity(), 10, 0.0);
  const std::vector<double> zero(10, 0.0);
  for (MinimizerKind k : kPointKinds) {
    const MinimizerResult r = minimize_pairs(k, p.m, p.d, zero);
    EXPECT_EQ(r.status, MinimizerStatus::kZeroWeight) << minimizer_name(k);
    EXPECT_TRUE(r.T.matrix().allFinite());
  }
}

TEST(Minimizers, SizeMismatchAndPlaneKindThrow) {
  std::vector<Eigen::Vector3d> a(3, Eigen::Vector3d::Zero()), b(4, Eigen::Vector3d::Zero());
  EXPECT_THROW(minimize_pairs(MinimizerKind::kSvd, a, b), InvalidArgument);
  EXPECT_THROW(minimize_pairs(MinimizerKind::kPointToPlane, a, a), InvalidArgument);
}

// Statistics relative to a far-away reference must not lose precision.
TEST(Minimizers, FarFromOriginKeepsPrecision) {
  std::mt19937_64 rng(8);
  const Eigen::Vector3d far(1e4, -2e4, 3e3);  // 10-20 km away
  const Transform T = random_transform(rng, 1.0, 2.0);
  Pairs p = make_pairs(rng, Transform::Identity(), 100, 0.0);
  for (std::size_t i = 0; i < p.d.size(); ++i) {
    p.d[i] += far;
    p.m[i] = T * p.d[i];
  }
  for (MinimizerKind k : kPointKinds) {
    const MinimizerResult r = minimize_pairs(k, p.m, p.d);
    ASSERT_TRUE(r.ok());
    EXPECT_LT(rotation_angle(r.T.inverse() * T), 1e-11) << minimizer_name(k);
    EXPECT_LT((r.T.translation() - T.translation()).norm(), 1e-7) << minimizer_name(k);
  }
}

TEST(PointToPlane, ExactForSmallMotionAndConvergesByIteration) {
  std::mt19937_64 rng(21);
  std::uniform_real_distribution<double> u(-3, 3);
  // Points on the six faces of a box, with their face normals.
  std::vector<Eigen::Vector3d> m, n;
  for (int face = 0; face < 6; ++face)
    for (int i = 0; i < 40; ++i) {
      Eigen::Vector3d p(u(rng), u(rng), u(rng));
      const int axis = face / 2;
      p(axis) = face % 2 ? 3.0 : -3.0;
      m.push_back(p);
      Eigen::Vector3d nn = Eigen::Vector3d::Zero();
      nn(axis) = face % 2 ? 1.0 : -1.0;
      n.push_back(nn);
    }
  const Transform T_true = make_transform(rotation_from_rotation_vector(Eigen::Vector3d(0.02, -0.03, 0.01)),
                                          Eigen::Vector3d(0.1, -0.05, 0.2));
  // d = T⁻¹ m: the points seen from a moved sensor; iterate the linearised step (same pairs).
  std::vector<Eigen::Vector3d> d;
  for (const auto& p : m) d.push_back(T_true.inverse() * p);
  Transform T = Transform::Identity();
  for (int it = 0; it < 10; ++it) {
    std::vector<Eigen::Vector3d> moved;
    for (const auto& p : d) moved.push_back(T * p);
    const MinimizerResult r = minimize_point_to_plane_pairs(m, moved, n);
    ASSERT_TRUE(r.ok()) << r.failure;
    T = r.T * T;
  }
  EXPECT_LT(pose_diff(T, T_true), 1e-9);
}

TEST(PointToPlane, SinglePlaneIsDegenerate) {
  std::vector<Eigen::Vector3d> m, d, n;
  for (int i = 0; i < 20; ++i) {
    m.emplace_back(i % 5, i / 5, 0.0);
    d.emplace_back(i % 5 + 0.1, i / 5, 0.05);
    n.emplace_back(0, 0, 1);
  }
  const MinimizerResult r = minimize_point_to_plane_pairs(m, d, n);
  EXPECT_EQ(r.status, MinimizerStatus::kDegenerate);
  EXPECT_TRUE(r.T.matrix().allFinite());
  EXPECT_EQ(minimize_point_to_plane_pairs(std::span(m).first(4), std::span(d).first(4), std::span(n).first(4)).status,
            MinimizerStatus::kTooFewPairs);
}

}  // namespace
}  // namespace rescuemap
