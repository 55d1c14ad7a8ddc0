#pragma once
// Helpers for the search tests: synthetic point sets and oracle comparisons.

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include "rescuemap/search/backends/brute_force.hpp"
#include "rescuemap/search/nn_index.hpp"

namespace rescuemap::testing {

// Squared distances from two backends agree up to float rounding: each may sum
// dx²+dy²+dz² in its own order, with or without fused multiply-add (clang contracts
// by default, GCC at -O3 -march=native differently), so the last bits can differ.
inline bool same_sq_dist(float a, float b) {
  return std::abs(a - b) <= 8.0F * std::numeric_limits<float>::epsilon() * std::max({a, b, 1e-30F});
}

// The same 1-NN answer: both found at the same distance, or both not found, or a
// neighbour that lies exactly on the bound (within rounding) found by only one.
inline bool same_answer(const Neighbor& a, const Neighbor& b, float max_dist) {
  if (a.found() && b.found()) return same_sq_dist(a.sq_dist, b.sq_dist);
  if (a.found() == b.found()) return true;
  const Neighbor& f = a.found() ? a : b;
  return std::isfinite(max_dist) && same_sq_dist(f.sq_dist, max_dist * max_dist);
}

inline std::vector<Point3f> uniform_points(std::size_t n, unsigned seed, float extent = 1.0F) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> u(-extent, extent);
  std::vector<Point3f> pts(n);
  for (auto& p : pts) p = Point3f(u(rng), u(rng), u(rng));
  return pts;
}

// Compares nearest() of `index` with brute force for every query and bound.

// As above against precomputed oracle answers (brute force once, many backends).
inline void expect_nearest_matches(const NearestNeighborIndex& index, const std::vector<Neighbor>& truth,
                                   const std::vector<Point3f>& queries, float max_dist, const std::string& what) {
  int mismatches = 0;
  for (std::size_t i = 0; i < queries.size(); ++i) {
    const Neighbor a = index.nearest(queries[i], max_dist);
    const Neighbor& b = truth[i];
    if (!same_answer(a, b, max_dist)) {
      if (++mismatches <= 5)
        ADD_FAILURE() << what << " " << index.name() << " query " << i << " max_dist " << max_dist << ": found "
                      << a.found() << " d2 " << a.sq_dist << " vs brute " << b.found() << " d2 " << b.sq_dist;
    }
  }
  EXPECT_EQ(mismatches, 0) << what << " " << index.name() << " max_dist " << max_dist;
  // The batch path (chained hints, the cached kd-tree's bottom-up start) against the same oracle.
  std::vector<Neighbor> batch(queries.size());
  index.nearest_batch(queries, max_dist, batch, 1);
  int batch_mismatches = 0;
  for (std::size_t i = 0; i < queries.size(); ++i) {
    const Neighbor& a = batch[i];
    const Neighbor& b = truth[i];
    if (!same_answer(a, b, max_dist)) {
      if (++batch_mismatches <= 5)
        ADD_FAILURE() << what << " " << index.name() << " batch query " << i << " max_dist " << max_dist
                      << ": found " << a.found() << " d2 " << a.sq_dist << " vs brute " << b.found() << " d2 "
                      << b.sq_dist;
    }
  }
  EXPECT_EQ(batch_mismatches, 0) << what << " " << index.name() << " batch, max_dist " << max_dist;
}

inline void expect_nearest_matches(const NearestNeighborIndex& index, const BruteForceIndex& brute,
                                   const std::vector<Point3f>& queries, float max_dist, const std::string& what) {
  std::vector<Neighbor> truth(queries.size());
  for (std::size_t i = 0; i < queries.size(); ++i) truth[i] = brute.nearest(queries[i], max_dist);
  expect_nearest_matches(index, truth, queries, max_dist, what);
}

inline void expect_same_list(const std::vector<Neighbor>& a, const std::vector<Neighbor>& b, const std::string& what) {
  ASSERT_EQ(a.size(), b.size()) << what;
  for (std::size_t j = 0; j < a.size(); ++j) ASSERT_TRUE(same_sq_dist(a[j].sq_dist, b[j].sq_dist))
        << what << " rank " << j << ": " << a[j].sq_dist << " vs " << b[j].sq_dist;
}

inline void expect_knn_matches(const NearestNeighborIndex& index, const BruteForceIndex& brute,
                               const std::vector<Point3f>& queries, std::size_t k, float max_dist,
                               const std::string& what) {
  std::vector<Neighbor> a, b;
  for (std::size_t i = 0; i < queries.size(); ++i) {
    index.knn(queries[i], k, max_dist, a);
    brute.knn(queries[i], k, max_dist, b);
    expect_same_list(a, b, what + " " + index.name() + " knn k=" + std::to_string(k) + " q" + std::to_string(i));
    if (::testing::Test::HasFatalFailure()) return;
  }
}

inline void expect_radius_matches(const NearestNeighborIndex& index, const BruteForceIndex& brute,
                                  const std::vector<Point3f>& queries, float r, std::size_t cap,
                                  const std::string& what) {
  std::vector<Neighbor> a, b;
  for (std::size_t i = 0; i < queries.size(); ++i) {
    index.radius(queries[i], r, cap, a);
    brute.radius(queries[i], r, cap, b);
    expect_same_list(a, b,
                     what + " " + index.name() + " radius cap=" + std::to_string(cap) + " q" + std::to_string(i));
    if (::testing::Test::HasFatalFailure()) return;
  }
}

}  // namespace rescuemap::testing
