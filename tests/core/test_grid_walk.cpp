// The grid walk (Amanatides & Woo) against dense sampling of the segment, in 2D and 3D.

#include <gtest/gtest.h>

#include <array>
#include <cstdint>
#include <random>
#include <set>
#include <vector>

#include "rescuemap/core/grid_walk.hpp"

namespace rescuemap {
namespace {

template <int N>
void check_random_segments(std::uint32_t seed) {
  using Vec = Eigen::Matrix<double, N, 1>;
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> coord(-3.0, 3.0);
  const double inv = 1.0 / 0.05;
  for (int trial = 0; trial < 300; ++trial) {
    Vec a, b;
    for (int k = 0; k < N; ++k) {
      a[k] = coord(rng);
      b[k] = a[k] + 0.5 * coord(rng);
    }
    std::vector<std::array<std::int64_t, N>> cells;
    std::vector<std::pair<double, double>> ts;
    walk_grid<N>(a, b, inv, [&](const std::array<std::int64_t, N>& c, double t_in, double t_out) {
      cells.push_back(c);
      ts.emplace_back(t_in, t_out);
    });
    ASSERT_FALSE(cells.empty());
    std::array<std::int64_t, N> ca{}, cb{};
    for (int k = 0; k < N; ++k) {
      ca[k] = voxel_coord(a[k], inv);
      cb[k] = voxel_coord(b[k], inv);
    }
    EXPECT_EQ(cells.front(), ca);
    EXPECT_EQ(cells.back(), cb);
    EXPECT_EQ(ts.front().first, 0.0);
    EXPECT_EQ(ts.back().second, 1.0);
    for (std::size_t m = 0; m < cells.size(); ++m) {
      // Contiguous, increasing parameter ranges, and the segment's point in the middle
      // of each range lies in that cell: the ranges are the cells' parts of the segment.
      EXPECT_LE(ts[m].first, ts[m].second);
      if (m > 0) {
        EXPECT_EQ(ts[m].first, ts[m - 1].second);
        int moved = 0;
        for (int k = 0; k < N; ++k) moved += std::abs(cells[m][k] - cells[m - 1][k]);
        EXPECT_EQ(moved, 1) << "face neighbours";
      }
      if (ts[m].second - ts[m].first > 1e-9) {
        const Vec mid = a + 0.5 * (ts[m].first + ts[m].second) * (b - a);
        for (int k = 0; k < N; ++k) EXPECT_EQ(voxel_coord(mid[k], inv), cells[m][k]) << "trial " << trial;
      }
    }
    // Every cell a dense sampling of the segment meets is walked.
    const std::set<std::array<std::int64_t, N>> walked(cells.begin(), cells.end());
    for (int s = 0; s <= 20000; ++s) {
      const Vec p = a + (s / 20000.0) * (b - a);
      std::array<std::int64_t, N> c{};
      for (int k = 0; k < N; ++k) c[k] = voxel_coord(p[k], inv);
      ASSERT_TRUE(walked.count(c)) << "trial " << trial << " sample " << s;
    }
  }
}

TEST(GridWalk, VisitsExactlyTheCellsOfTheSegmentIn2D) { check_random_segments<2>(7); }
TEST(GridWalk, VisitsExactlyTheCellsOfTheSegmentIn3D) { check_random_segments<3>(11); }

TEST(GridWalk, ASegmentInsideOneCellVisitsItOnce) {
  int visits = 0;
  walk_grid<2>(Eigen::Vector2d(0.01, 0.01), Eigen::Vector2d(0.02, 0.03), 20.0,
               [&](const std::array<std::int64_t, 2>& c, double t_in, double t_out) {
                 ++visits;
                 EXPECT_EQ(c[0], 0);
                 EXPECT_EQ(c[1], 0);
                 EXPECT_EQ(t_in, 0.0);
                 EXPECT_EQ(t_out, 1.0);
               });
  EXPECT_EQ(visits, 1);
}

}  // namespace
}  // namespace rescuemap
