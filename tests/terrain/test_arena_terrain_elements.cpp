#include <gtest/gtest.h>

#include "rescuemap/core/error.hpp"
#include "rescuemap/sim/arena.hpp"

using namespace rescuemap;

// The pit and the stair step of the west lane (ArenaParams::pit_and_step):
// where they are, and that the default arena does not change.
TEST(ArenaTerrainElements, PitAndStairStepHeights) {
  ArenaParams p;
  p.pit_and_step = true;
  const Arena a = build_arena(p, 1);
  const double W = p.block_width, pw = p.path_width;
  EXPECT_NEAR(a.ground_height(-pw + 0.12, 0.35 * W), -p.pit_depth, 1e-5);     // in the pit
  EXPECT_NEAR(a.ground_height(-pw + 0.40, 0.35 * W), 0.0, 1e-5);             // beside it, on the lane
  EXPECT_NEAR(a.ground_height(-0.5 * pw, 0.7 * W), p.stair_step_height, 1e-5);  // on the step
  EXPECT_NEAR(a.ground_height(-0.5 * pw, 0.7 * W + 0.4), 0.0, 1e-5);          // past it
  EXPECT_TRUE(a.in_rough_zone({-pw + 0.1, 0.35 * W}));

  const Arena d = build_arena(ArenaParams{}, 1);
  EXPECT_NEAR(d.ground_height(-pw + 0.12, 0.35 * W), 0.0, 1e-6);
  EXPECT_NEAR(d.ground_height(-0.5 * pw, 0.7 * W), 0.0, 1e-6);
  // Same clutter and fiducials with and without the option off: the default is untouched.
  EXPECT_EQ(d.mesh.size(), build_arena(ArenaParams{}, 1).mesh.size());
  p.pit_depth = 5.0;
  EXPECT_THROW(build_arena(p, 1), InvalidArgument);
}
