// The pieces of online loop closing: pose uncertainty along a chain, ELCH's
// error distribution, Scan Context, and the loop closer's verification and
// consistency rules on synthetic scans with known poses.

#include <cmath>
#include <cstdio>
#include <random>
#include <vector>

#include <gtest/gtest.h>

#include "rescuemap/core/error.hpp"
#include "rescuemap/core/rotation.hpp"
#include "rescuemap/core/units.hpp"
#include "rescuemap/mapping/elch.hpp"
#include "rescuemap/mapping/loop_closure.hpp"
#include "rescuemap/mapping/pose_uncertainty.hpp"
#include "rescuemap/mapping/scan_context.hpp"

namespace rescuemap {
namespace {

Transform planar(double x, double y, double yaw_deg) {
  return make_transform(rotation_from_rpy(0, 0, yaw_deg * kDeg), Eigen::Vector3d(x, y, 0));
}

TEST(PoseUncertainty, GrowsAlongAChainAndMatchesMonteCarlo) {
  // A 10-step chain of 1 m steps turning 9° each; σ from the drift model compounded
  // to first order, against sampling the same noise model.
  DriftModel m;
  const Transform Z = planar(1.0, 0.0, 9.0);
  const Matrix6d sz = step_covariance(Z, m);
  Matrix6d s = Matrix6d::Zero();
  std::vector<double> traces;
  for (int k = 0; k < 10; ++k) {
    s = compound_covariance(s, Z, sz);
    traces.push_back(s.bottomRightCorner<3, 3>().trace());
  }
  for (std::size_t k = 1; k < traces.size(); ++k) EXPECT_GT(traces[k], traces[k - 1]);
  // Monte Carlo of the same perturbation model: T ← T · (Exp(ω), v) per step.
  std::mt19937 rng(5);
  std::normal_distribution<double> n(0.0, 1.0);
  const double st = std::sqrt(sz(3, 3)), sr = std::sqrt(sz(0, 0));
  Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
  Transform nominal = Transform::Identity();
  for (int k = 0; k < 10; ++k) nominal = nominal * Z;
  const int runs = 20000;
  for (int r = 0; r < runs; ++r) {
    Transform T = Transform::Identity();
    for (int k = 0; k < 10; ++k) {
      const Transform noisy = Z * make_transform(rotation_from_rotation_vector(Eigen::Vector3d(n(rng), n(rng), n(rng)) * sr),
                                                 Eigen::Vector3d(n(rng), n(rng), n(rng)) * st);
      T = T * noisy;
    }
    const Eigen::Vector3d d = T.translation() - nominal.translation();
    cov += d * d.transpose();
  }
  cov /= runs;
  const Eigen::Matrix3d pred = position_covariance_in_map(nominal, s);
  EXPECT_NEAR(cov.trace(), pred.trace(), 0.1 * pred.trace());
}

TEST(Elch, DistributesTheLoopErrorAndLandsTheLastScanExactly) {
  // A square loop of 8 scans whose heading drifted 1°/step: the last scan is 8° and
  // some metres off where the loop edge puts it.
  std::vector<Transform> truth, poses;
  for (int k = 0; k < 8; ++k) {
    const double a = k * 45.0;
    truth.push_back(planar(5 * std::cos(a * kDeg), 5 * std::sin(a * kDeg), a + 90));
  }
  poses.push_back(truth[0]);
  for (int k = 1; k < 8; ++k)
    poses.push_back(poses[k - 1] * planar(0, 0, 1.0) * (truth[k - 1].inverse() * truth[k]));
  poses.push_back(poses.back() * planar(1, 0, 0));  // one scan after the loop
  const Transform after_rel = poses[7].inverse() * poses[8];
  std::vector<int> loop = {0, 1, 2, 3, 4, 5, 6, 7};
  std::vector<double> w(8, 1.0);
  std::vector<int> after = {8};
  const double err_before = translation_norm(truth[7].inverse() * poses[7]);
  distribute_loop_error(poses, loop, w, truth[7], after);
  EXPECT_LT(translation_norm(truth[7].inverse() * poses[7]), 1e-9);
  EXPECT_EQ(translation_norm(poses[0].inverse() * truth[0]), 0.0);  // the first scan stays
  // The intermediate scans move part of the way: each ends closer to the truth than before.
  for (int k = 1; k < 7; ++k) EXPECT_LT(translation_norm(truth[k].inverse() * poses[k]), err_before) << k;
  // The scan after the loop moved rigidly with the last one.
  EXPECT_LT(translation_norm((poses[7].inverse() * poses[8]).inverse() * after_rel), 1e-9);
  EXPECT_THROW(distribute_loop_error(poses, std::vector<int>{0}, std::vector<double>{1}, truth[7]), InvalidArgument);
  EXPECT_THROW(distribute_loop_error(poses, std::vector<int>{0, 99}, std::vector<double>{1, 1}, truth[7]),
               InvalidArgument);
}

// A place: box-shaped buildings of several heights around the origin (map frame).
std::vector<Point3f> town(unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> u(0.0f, 1.0f);
  std::vector<Point3f> pts;
  for (int b = 0; b < 12; ++b) {
    const float a = 0.52f * b, r = 8.0f + 6.0f * u(rng), h = 2.0f + 8.0f * u(rng);
    const Point3f c(r * std::cos(a), r * std::sin(a), 0);
    for (int k = 0; k < 400; ++k) pts.emplace_back(c + Point3f(2 * u(rng) - 1, 2 * u(rng) - 1, h * u(rng)));
  }
  for (int k = 0; k < 3000; ++k) pts.emplace_back(40 * u(rng) - 20, 40 * u(rng) - 20, 0.0f);
  return pts;
}

TEST(ScanContext, FindsThePlaceAndItsYaw) {
  const std::vector<Point3f> place = town(3), other = town(99);
  // The same place seen with the scanner turned 72° (and 0.4 m away), and another place.
  const Transform T_turned = planar(0.4, -0.2, 72.0);
  std::vector<Point3f> turned = place;
  transform_in_place(T_turned.inverse(), turned);
  ScanContextParams p;
  p.height_offset = 0.0;
  const ScanContext a = make_scan_context(place, p), b = make_scan_context(turned, p), c = make_scan_context(other, p);
  const ScanContextMatch same = match_scan_context(b, a), diff = match_scan_context(b, c);
  EXPECT_LT(same.distance, 0.2);
  EXPECT_GT(diff.distance, same.distance + 0.1);
  // b's frame is turned +72° against a's: directions in b appear 72° further in a.
  EXPECT_NEAR(same.yaw / kDeg, 72.0, 6.0);
  EXPECT_LT(ring_key_distance(a, b), ring_key_distance(a, c));
  p.num_rings = 1;
  EXPECT_THROW(make_scan_context(place, p), InvalidArgument);
}

TEST(LoopCloser, RadiusGrowsWithTheChainAndFallsBackAfterAClosure) {
  LoopClosureParams p;
  LoopCloser lc(p, IcpParams{});
  std::vector<Point3f> none;
  lc.add_scan(0, none, Transform::Identity(), -1, Transform::Identity());
  Transform T = Transform::Identity();
  for (int j = 1; j <= 60; ++j) {
    const Transform step = planar(2.0, 0.0, 3.0);
    T = T * step;
    lc.add_scan(j, none, T, j - 1, step);
  }
  EXPECT_DOUBLE_EQ(lc.search_radius(1), p.min_radius);
  EXPECT_GT(lc.search_radius(60), lc.search_radius(30));
  EXPECT_GT(lc.search_radius(60), 2 * p.min_radius);
  EXPECT_LE(lc.search_radius(60), p.max_radius);
  lc.loop_closed(0, 60);
  EXPECT_DOUBLE_EQ(lc.search_radius(60), p.min_radius);
}


// Walls and floor of a small town, sampled anew for each scan (two scans of one place
// never hold the same points), in the map frame.
std::vector<Point3f> town_surfaces(std::mt19937& rng, int n) {
  std::uniform_real_distribution<float> u(0.0f, 1.0f);
  std::vector<Point3f> pts;
  struct Box { float x, y, w, d, h; };
  const Box boxes[] = {{6, 2, 3, 4, 5}, {-7, 4, 4, 3, 8}, {1, -8, 5, 2, 4}, {-3, 9, 2, 2, 6}, {9, -6, 3, 3, 3}};
  for (int k = 0; k < n; ++k) {
    const float r = u(rng);
    if (r < 0.3f) {
      pts.emplace_back(30 * u(rng) - 15, 30 * u(rng) - 15, 0.0f);
      continue;
    }
    const Box& b = boxes[static_cast<int>(u(rng) * 4.999f)];
    const float t = u(rng), z = b.h * u(rng);
    switch (static_cast<int>(u(rng) * 3.999f)) {
      case 0: pts.emplace_back(b.x + b.w * t, b.y, z); break;
      case 1: pts.emplace_back(b.x + b.w * t, b.y + b.d, z); break;
      case 2: pts.emplace_back(b.x, b.y + b.d * t, z); break;
      default: pts.emplace_back(b.x + b.w, b.y + b.d * t, z); break;
    }
  }
  return pts;
}

TEST(LoopCloser, RefinesAVerifiedEdgeWithTheMappersFinerRegistration) {
  // Scan 1 sees scan 0's place again; its current pose is 12 cm / 0.6° off (within
  // agree_m / agree_deg: taken at once). The verification alone stops at its 0.3 m
  // point-to-point; with refine the edge is registered again down to the mapper's 2 cm.
  std::mt19937 rng(11);
  const Transform T01 = planar(0.6, 0.3, 5.0);  // true pose of scan 1 in scan 0's frame
  std::vector<std::vector<Point3f>> reduced(2);
  // Each scan sees the place to 9 m from where it stands (partial overlap, where a wide
  // correspondence distance pulls the pairs at the edges of the overlap sideways), with 1 cm noise.
  std::normal_distribution<float> noise(0.0f, 0.01f);
  for (int k = 0; k < 2; ++k) {
    std::vector<Point3f> pts = town_surfaces(rng, 12000);
    transform_in_place((k == 0 ? Transform::Identity() : T01).inverse(), pts);
    for (const Point3f& q : pts)
      if (q.head<2>().norm() < 9.0f)
        reduced[static_cast<std::size_t>(k)].push_back(q + Point3f(noise(rng), noise(rng), noise(rng)));
  }
  const std::vector<Transform> poses = {Transform::Identity(), T01 * planar(0.1, -0.06, 0.6)};
  const std::vector<char> accepted = {1, 1};
  IcpParams reg;
  reg.max_dist = 0.3;
  reg.min_dist = 0.02;
  reg.shrink = 0.8;
  reg.max_iterations = 60;
  auto edge_error = [&](bool refine, double* rmse) {
    LoopClosureParams p;
    p.min_gap = 1;
    p.descriptor = false;
    p.refine = refine;
    LoopCloser lc(p, IcpParams{});
    lc.add_scan(0, reduced[0], poses[0], -1, Transform::Identity());
    lc.add_scan(1, reduced[1], poses[1], 0, poses[1]);
    const std::vector<std::span<const Point3f>> views(reduced.begin(), reduced.end());
    LoopContext ctx{views, poses, accepted, &reg};
    bool correct = true;
    const std::vector<LoopEdge> edges = lc.detect(1, ctx, &correct);
    EXPECT_FALSE(correct);  // it agrees with the current poses: it refines, it does not correct
    EXPECT_EQ(edges.size(), 1u);
    if (edges.empty()) return 1e9;
    *rmse = edges[0].rmse;
    return translation_norm(T01.inverse() * edges[0].T_i_j);
  };
  double rmse_coarse = 0, rmse_fine = 0;
  const double coarse = edge_error(false, &rmse_coarse), fine = edge_error(true, &rmse_fine);
  std::printf("  loop edge error: verification only %.4f m (rmse %.4f), refined %.4f m (rmse %.4f)\n", coarse,
              rmse_coarse, fine, rmse_fine);
  // The refinement ran at the mapper's finer distance and kept the edge on the place. Whether
  // it also lands closer to the truth depends on the sampling (7 mm against 19 mm with GCC's
  // build of this case, 11.6 against 10.8 mm with Clang's): it is not asserted, and the option
  // is off by default (LoopClosureParams::refine).
  EXPECT_LT(rmse_fine, 0.5 * rmse_coarse);
  EXPECT_LT(fine, 0.02);
  EXPECT_LT(coarse, 0.05);
}

}  // namespace
}  // namespace rescuemap
