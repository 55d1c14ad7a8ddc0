#include <cmath>
#include <filesystem>
#include <string>
#include <random>
#include <vector>

#include <gtest/gtest.h>

#include "rescuemap/core/error.hpp"
#include "rescuemap/io/png_image.hpp"
#include "rescuemap/io/top_view.hpp"

#include "io_test_util.hpp"

namespace rescuemap {
namespace {

using ::rescuemap::testing::TempDir;  // tests/io/io_test_util.hpp

// A 10 m x 5 m floor (z = 0) with a 2 m tall box at x in [6, 7], y in [1, 2].
std::vector<Point3f> floor_and_box() {
  std::vector<Point3f> pts;
  for (int i = 0; i <= 200; ++i)
    for (int j = 0; j <= 100; ++j) pts.emplace_back(0.05f * i, 0.05f * j, 0.0f);
  for (int i = 0; i <= 20; ++i)
    for (int j = 0; j <= 20; ++j) pts.emplace_back(6.0f + 0.05f * i, 1.0f + 0.05f * j, 2.0f);
  return pts;
}

std::vector<Transform> straight_path(int n) {
  std::vector<Transform> poses;
  for (int i = 0; i < n; ++i) {
    Transform T = Transform::Identity();
    T.translation() = Eigen::Vector3d(1.0 + 2.0 * i, 2.5, 0.3);
    poses.push_back(T);
  }
  return poses;
}

Rgb pixel_at(const TopView& v, double x, double y) {
  const Eigen::Vector2d p = v.frame.pixel(x, y);
  return v.image.at(static_cast<int>(std::floor(p.x())), static_cast<int>(std::floor(p.y())));
}

TEST(TopView, FitToSizeGivesTheExpectedDimensions) {
  TopViewOptions opt;
  opt.width = 400;
  opt.height = 400;
  opt.margin = 20;
  opt.draw_trajectory = false;
  const TopView v = render_top_view(floor_and_box(), {}, opt);
  // 10 m over 400 - 2*20 - 1 = 359 px; 5 m then need ceil(179.5) + 1 + 40 = 221 px.
  EXPECT_EQ(v.image.width, 400);
  EXPECT_EQ(v.image.height, 221);
  EXPECT_NEAR(v.frame.resolution, 10.0 / 359.0, 1e-12);
}

TEST(TopView, FixedResolutionGivesTheExpectedDimensions) {
  TopViewOptions opt;
  opt.resolution = 0.05;
  opt.margin = 10;
  opt.draw_trajectory = false;
  const TopView v = render_top_view(floor_and_box(), {}, opt);
  EXPECT_EQ(v.image.width, 200 + 1 + 20);
  EXPECT_EQ(v.image.height, 100 + 1 + 20);
  opt.resolution = 1e-4;  // 100,000 px wide: refused
  EXPECT_THROW(render_top_view(floor_and_box(), {}, opt), InvalidArgument);
}

TEST(TopView, PointsArePaintedByHeightAndEmptySpaceStaysBlank) {
  TopViewOptions opt;
  opt.draw_trajectory = false;
  opt.draw_scale_bar = false;
  opt.colour_low = 0.0;
  opt.colour_high = 2.0;
  const TopView v = render_top_view(floor_and_box(), {}, opt);
  EXPECT_EQ(pixel_at(v, 2.0, 2.0), colormap_rgb(Colormap::kTurbo, 0.0));   // floor: low end
  EXPECT_EQ(pixel_at(v, 6.5, 1.5), colormap_rgb(Colormap::kTurbo, 1.0));   // box top wins over the floor
  EXPECT_EQ(v.image.at(2, 2), opt.background);                             // the margin
  EXPECT_EQ(v.frame.points_drawn, 201u * 101u + 21u * 21u);
  // Clipping the box away by height leaves the floor colour there.
  opt.z_max = 1.0;
  const TopView clipped = render_top_view(floor_and_box(), {}, opt);
  EXPECT_EQ(pixel_at(clipped, 6.5, 1.5), colormap_rgb(Colormap::kTurbo, 0.0));
  EXPECT_EQ(clipped.frame.points_drawn, 201u * 101u);
}

TEST(TopView, TrajectoryAndRejectedPosesAreDrawn) {
  TopViewOptions opt;
  opt.draw_scale_bar = false;
  opt.rejected = {false, true, false, false};
  const auto poses = straight_path(4);
  const TopView v = render_top_view(floor_and_box(), poses, opt);
  EXPECT_EQ(pixel_at(v, 1.0, 2.5), opt.pose_colour);        // marker centre of an accepted scan
  EXPECT_EQ(pixel_at(v, 3.0, 2.5), opt.rejected_colour);    // rejected scan
  EXPECT_EQ(pixel_at(v, 4.0, 2.5), opt.trajectory_colour);  // between two poses: the polyline
  opt.rejected = {true};
  EXPECT_THROW(render_top_view(floor_and_box(), poses, opt), InvalidArgument);
}

TEST(TopView, ScaleBarIsDrawnInTheCorner) {
  TopViewOptions opt;
  opt.draw_trajectory = false;
  opt.width = 800;
  opt.height = 600;
  const TopView with = render_top_view(floor_and_box(), {}, opt);
  opt.draw_scale_bar = false;
  const TopView without = render_top_view(floor_and_box(), {}, opt);
  int black = 0;
  for (int y = with.image.height - opt.margin * 3; y < with.image.height; ++y)
    for (int x = 0; x < with.image.width / 3; ++x)
      if (with.image.at(x, y) == (Rgb{0, 0, 0}) && without.image.at(x, y) != (Rgb{0, 0, 0})) ++black;
  EXPECT_GT(black, 50);
}

TEST(TopView, WritesAPngOfTheRenderedImage) {
  TempDir dir;
  TopViewOptions opt;
  opt.colormap = Colormap::kViridis;
  const auto pts = floor_and_box();
  const auto poses = straight_path(5);
  write_top_view_png(dir / "top.png", pts, poses, opt);
  const RgbImage back = read_png(dir / "top.png");
  const TopView v = render_top_view(pts, poses, opt);
  EXPECT_EQ(back.width, v.image.width);
  EXPECT_EQ(back.height, v.image.height);
  EXPECT_EQ(back.pixels, v.image.pixels);
}

TEST(TopView, ColormapsRunFromBlueToRedOrYellow) {
  // viridis runs dark purple -> yellow; turbo blue -> green -> dark red (its
  // polynomial fit is a dark grey at exactly 0, so look just inside the ends).
  EXPECT_EQ(colormap_rgb(Colormap::kViridis, 0.0), (Rgb{68, 1, 84}));
  EXPECT_EQ(colormap_rgb(Colormap::kViridis, 1.0), (Rgb{253, 231, 37}));
  const Rgb t0 = colormap_rgb(Colormap::kTurbo, 0.1), t1 = colormap_rgb(Colormap::kTurbo, 0.9);
  const Rgb mid = colormap_rgb(Colormap::kTurbo, 0.5);
  EXPECT_GT(t0.b, 200);
  EXPECT_LT(t0.r, 100);
  EXPECT_GT(mid.g, 240);
  EXPECT_GT(t1.r, 170);
  EXPECT_LT(t1.b, 20);
  EXPECT_EQ(colormap_rgb(Colormap::kTurbo, -3.0), colormap_rgb(Colormap::kTurbo, 0.0));  // clamped
  EXPECT_EQ(colormap_from_name("viridis"), Colormap::kViridis);
  EXPECT_THROW(colormap_from_name("jet"), InvalidArgument);
}

TEST(TopView, RefusesBadOptionsAndEmptyInput) {
  TopViewOptions opt;
  EXPECT_THROW(render_top_view({}, {}, opt), InvalidArgument);
  opt.width = 10;
  EXPECT_THROW(opt.validate(), InvalidArgument);
  opt = {};
  opt.resolution = -1.0;
  EXPECT_THROW(opt.validate(), InvalidArgument);
  opt = {};
  opt.z_min = 2.0;
  opt.z_max = 1.0;
  EXPECT_THROW(opt.validate(), InvalidArgument);
  opt = {};
  opt.point_size = 0;
  EXPECT_THROW(opt.validate(), InvalidArgument);
  const std::vector<Point3f> bad = {Point3f(0, 0, 0), Point3f(NAN, 0, 0)};
  EXPECT_THROW(render_top_view(bad, {}, TopViewOptions{}), InvalidArgument);
  // Poses alone are enough to draw something.
  const TopView v = render_top_view({}, straight_path(3), TopViewOptions{});
  EXPECT_GT(v.image.width, 0);
}

TEST(TopView, FixedResolutionPutsAPointWhereTheFrameSays) {
  // Three points; with 0.1 m/px and point_size 3 each becomes a 3x3 block
  // centred on the pixel frame.pixel() names.
  const std::vector<Point3f> pts = {Point3f(0.0f, 0.0f, 0.0f), Point3f(5.0f, 2.0f, 1.0f), Point3f(2.0f, 4.0f, 0.5f)};
  TopViewOptions opt;
  opt.resolution = 0.1;
  opt.margin = 5;
  opt.point_size = 3;
  opt.draw_scale_bar = false;
  opt.colour_low = 0.0;
  opt.colour_high = 1.0;
  const TopView v = render_top_view(pts, {}, opt);
  EXPECT_EQ(v.image.width, 50 + 1 + 10);
  EXPECT_EQ(v.image.height, 40 + 1 + 10);
  const Eigen::Vector2d p = v.frame.pixel(5.0, 2.0);
  const int u = static_cast<int>(std::floor(p.x())), w = static_cast<int>(std::floor(p.y()));
  for (int dv = -1; dv <= 1; ++dv)
    for (int du = -1; du <= 1; ++du) EXPECT_EQ(v.image.at(u + du, w + dv), colormap_rgb(Colormap::kTurbo, 1.0));
  EXPECT_EQ(v.image.at(u + 2, w), opt.background);
  // World y up is image v down: the point at y = 4 is in a higher row than y = 0.
  EXPECT_LT(v.frame.pixel(2.0, 4.0).y(), v.frame.pixel(0.0, 0.0).y());
  int non_blank = 0;
  for (int y = 0; y < v.image.height; ++y)
    for (int x = 0; x < v.image.width; ++x) non_blank += v.image.at(x, y) != opt.background;
  EXPECT_EQ(non_blank, 27);
}

}  // namespace
}  // namespace rescuemap
