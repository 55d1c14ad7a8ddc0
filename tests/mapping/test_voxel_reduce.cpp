#include <gtest/gtest.h>

#include "rescuemap/core/error.hpp"
#include "rescuemap/mapping/voxel_reduce.hpp"

namespace rescuemap {
namespace {

TEST(VoxelReduce, CentroidAndFirstPerCell) {
  PointCloud c;
  c.points = {Point3f(0.01f, 0.01f, 0.01f), Point3f(0.03f, 0.05f, 0.07f), Point3f(1.05f, 0, 0),
              Point3f(-0.05f, 0, 0)};
  c.intensity = {1, 3, 5, 7};
  VoxelParams p;
  p.size = 0.1;
  const PointCloud cen = voxel_reduce(c, p);
  ASSERT_EQ(cen.size(), 3u);  // cells (0,0,0), (10,0,0), (-1,0,0), in order of first point
  EXPECT_NEAR(cen.points[0].x(), 0.02f, 1e-6);
  EXPECT_NEAR(cen.points[0].y(), 0.03f, 1e-6);
  EXPECT_NEAR(cen.points[0].z(), 0.04f, 1e-6);
  EXPECT_FLOAT_EQ(cen.intensity[0], 2.0f);
  EXPECT_EQ(cen.points[1], c.points[2]);
  EXPECT_EQ(cen.points[2], c.points[3]);
  p.mode = VoxelMode::kFirst;
  const PointCloud first = voxel_reduce(c, p);
  ASSERT_EQ(first.size(), 3u);
  EXPECT_EQ(first.points[0], c.points[0]);
  EXPECT_FLOAT_EQ(first.intensity[0], 1.0f);
}

// Cells 2^21 cells apart shared a packed key before, and their points were
// averaged into one point halfway between them.
TEST(VoxelReduce, FarApartCellsStayApart) {
  PointCloud c;
  const float far = static_cast<float>(1 << 21);  // 2^21 cells at 1 m: the old key's wrap-around
  c.points = {Point3f(0.5f, 0.5f, 0.5f), Point3f(far + 0.5f, 0.5f, 0.5f), Point3f(0.5f, far + 0.5f, -far + 0.5f)};
  VoxelParams p;
  p.size = 1.0;
  const PointCloud r = voxel_reduce(c, p);
  ASSERT_EQ(r.size(), 3u);
  for (std::size_t i = 0; i < 3; ++i) EXPECT_EQ(r.points[i], c.points[i]);
  // Coordinates beyond int64 cells (1e38 m at 1 mm) saturate instead of overflowing.
  c.points = {Point3f(3e38f, 0, 0), Point3f(-3e38f, 0, 0), Point3f(0, 0, 0)};
  p.size = 1e-3;
  EXPECT_EQ(voxel_reduce(c, p).size(), 3u);
}

TEST(VoxelReduce, OffReturnsTheCloudAndBadParamsAreRefused) {
  PointCloud c;
  c.points = {Point3f(0, 0, 0), Point3f(0, 0, 0)};
  EXPECT_EQ(voxel_reduce(c, VoxelParams{}).size(), 2u);
  VoxelParams p;
  p.size = -1;
  EXPECT_THROW(voxel_reduce(c, p), InvalidArgument);
  EXPECT_THROW(voxel_mode_from_name("median"), InvalidArgument);
  EXPECT_EQ(voxel_mode_from_name(voxel_mode_name(VoxelMode::kFirst)), VoxelMode::kFirst);
}

TEST(VoxelReduce, AtMostOnePointPerCell) {
  PointCloud c;
  for (int i = 0; i < 1000; ++i) c.points.emplace_back(0.001f * i, 0.0005f * i, 0.0f);
  VoxelParams p;
  p.size = 0.05;
  const PointCloud r = voxel_reduce(c, p);
  EXPECT_EQ(r.size(), 20u);  // x spans 0..1 m in 5 cm cells; y spans 0..0.5 within those cells
  for (std::size_t i = 0; i < r.size(); ++i)
    for (std::size_t j = i + 1; j < r.size(); ++j) EXPECT_GT((r.points[i] - r.points[j]).norm(), 0.01f);
}

}  // namespace
}  // namespace rescuemap
