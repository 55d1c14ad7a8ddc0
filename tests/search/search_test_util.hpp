#pragma once
// Helpers for the search tests: synthetic point sets and oracle comparisons.

#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <string>
#include <vector>

#include "rescuemap/search/backends/brute_force.hpp"
#include "rescuemap/search/nn_index.hpp"

namespace rescuemap::testing {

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
    if (a.found() != b.found() || (b.found() && a.sq_dist != b.sq_dist)) {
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
    if (a.found() != b.found() || (b.found() && a.sq_dist != b.sq_dist)) {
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
  for (std::size_t j = 0; j < a.size(); ++j) ASSERT_EQ(a[j].sq_dist, b[j].sq_dist) << what << " rank " << j;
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
