// GET /api/terrain's layer (server/live_terrain.hpp): classes from the live map's scans at
// their current poses, grown scan by scan, rebuilt when a loop closure moves the scans.
#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include <nlohmann/json.hpp>

#include "rescuemap/core/error.hpp"
#include "rescuemap/server/live_map.hpp"
#include "rescuemap/server/live_terrain.hpp"

using namespace rescuemap;
using namespace rescuemap::server;

namespace {
namespace live_terrain_test {

// A 2 m × 2 m floor at z = 0 (2 cm spacing) with a 1 m wall along x = 2.
PointCloud floor_and_wall() {
  PointCloud c;
  for (int i = 0; i <= 100; ++i)
    for (int j = 0; j <= 100; ++j) c.points.emplace_back(0.02f * i, 0.02f * j, 0.0f);
  for (int j = 0; j <= 100; ++j)
    for (int k = 0; k <= 50; ++k) c.points.emplace_back(2.0f, 0.02f * j, 0.02f * k);
  return c;
}

char class_at(const nlohmann::json& t, double x, double y) {
  const double cell = t["cell_size"], x0 = t["x0"], y0 = t["y0"];
  const int nx = t["nx"], ny = t["ny"];
  const int i = static_cast<int>(std::floor((x - x0) / cell)), j = static_cast<int>(std::floor((y - y0) / cell));
  if (i < 0 || j < 0 || i >= nx || j >= ny) return '0';
  return t["classes"].get<std::string>().at(static_cast<std::size_t>(j) * static_cast<std::size_t>(nx) +
                                            static_cast<std::size_t>(i));
}

TEST(LiveTerrain, ScansAreInsertedFromTheScannerOriginInTheScanFrame) {
  // The range limit is measured from sensor_in_scan (moved with the scan's pose): from
  // 0.45 m above the scan origin the floor is within 5 m, from 50 m away none of it is.
  auto free_cells = [](const Eigen::Vector3d& sensor) {
    LiveMap map;
    LiveTerrainParams p;
    p.elevation.cell_size = 0.1;
    p.elevation.max_range = 5.0;
    p.traversability.robot.footprint_radius = 0.15;
    p.sensor_in_scan = sensor;
    LiveTerrain terrain(map, p);
    PublishedScan r0;
    r0.index = 0;
    Transform T = Transform::Identity();
    T.translation() = Eigen::Vector3d(10.0, 0.0, 0.0);
    map.add_scan(r0, floor_and_wall(), T);
    return nlohmann::json::parse(terrain.json())["counts"]["free"].get<std::size_t>();
  };
  EXPECT_GT(free_cells({0.17, 0.0, 0.45}), 100u);
  EXPECT_EQ(free_cells({50.0, 0.0, 0.45}), 0u);
}

// The layer separates surfaces by the robot's height, as the terrain command (the
// serve profile has no overhang_gap key): a board 0.6 m over the floor is an overhang a
// 0.5 m robot drives under, and an obstacle for a 0.7 m one.
TEST(LiveTerrain, OverhangsAreJudgedByTheRobotsHeight) {
  auto class_under_board = [](double robot_height) {
    LiveMap map;
    LiveTerrainParams p;
    p.elevation.cell_size = 0.1;
    p.traversability.robot.footprint_radius = 0.15;
    p.traversability.robot.height = robot_height;
    p.sensor_in_scan = Eigen::Vector3d(1.0, 1.0, 3.0);  // above it all: every beam comes down
    LiveTerrain terrain(map, p);
    PointCloud c = floor_and_wall();
    for (int i = 0; i <= 20; ++i)
      for (int j = 0; j <= 20; ++j) c.points.emplace_back(0.8f + 0.02f * i, 0.8f + 0.02f * j, 0.6f);
    PublishedScan r0;
    r0.index = 0;
    map.add_scan(r0, c, Transform::Identity());
    return class_at(nlohmann::json::parse(terrain.json()), 1.0, 1.0);
  };
  EXPECT_EQ(class_under_board(0.5), '1');
  EXPECT_EQ(class_under_board(0.7), '3');
}

TEST(LiveTerrain, ClassesFollowTheScansAndTheirPoses) {
  LiveMap map;
  LiveTerrainParams p;
  p.elevation.cell_size = 0.1;
  p.traversability.robot.footprint_radius = 0.15;
  LiveTerrain terrain(map, p);
  nlohmann::json t = nlohmann::json::parse(terrain.json());
  EXPECT_EQ(t["counts"]["free"], 0);  // no scan yet: nothing known

  PublishedScan r0;
  r0.index = 0;
  map.add_scan(r0, floor_and_wall(), Transform::Identity());
  t = nlohmann::json::parse(terrain.json());
  EXPECT_EQ(t["classes"].get<std::string>().size(), static_cast<std::size_t>(t["nx"].get<int>() * t["ny"].get<int>()));
  EXPECT_EQ(class_at(t, 0.75, 1.0), '1');   // open floor
  EXPECT_EQ(class_at(t, 2.02, 1.0), '3');   // the wall
  EXPECT_EQ(class_at(t, -1.0, 1.0), '0');   // never seen
  const auto free0 = t["counts"]["free"].get<std::size_t>();
  EXPECT_GT(free0, 100u);
  EXPECT_EQ(terrain.json(), terrain.json());  // the same map state: the cached answer

  // A second scan 2 m further along y adds floor (incrementally, poses unchanged).
  PublishedScan r1;
  r1.index = 1;
  Transform T1 = Transform::Identity();
  T1.translation() = Eigen::Vector3d(0.0, 2.0, 0.0);
  map.add_scan(r1, floor_and_wall(), T1);
  t = nlohmann::json::parse(terrain.json());
  EXPECT_EQ(class_at(t, 0.75, 3.0), '1');
  EXPECT_GT(t["counts"]["free"].get<std::size_t>(), free0);

  // A loop closure moves scan 0 by 3 m in x: its floor and wall move with it.
  Transform moved = Transform::Identity();
  moved.translation() = Eigen::Vector3d(3.0, 0.0, 0.0);
  map.update_poses(1, {{0, moved}});
  t = nlohmann::json::parse(terrain.json());
  EXPECT_EQ(t["pose_version"], 1);
  EXPECT_EQ(class_at(t, 3.75, 1.0), '1');
  EXPECT_EQ(class_at(t, 5.02, 1.0), '3');
  EXPECT_EQ(class_at(t, 0.75, 1.0), '0');  // where scan 0 was before: nothing now
  EXPECT_EQ(class_at(t, 0.75, 3.0), '1');  // scan 1 stayed

  // A rejected scan is not terrain.
  PublishedScan r2;
  r2.index = 2;
  r2.accepted = false;
  Transform T2 = Transform::Identity();
  T2.translation() = Eigen::Vector3d(-10.0, 0.0, 0.0);
  map.add_scan(r2, floor_and_wall(), T2);
  t = nlohmann::json::parse(terrain.json());
  EXPECT_EQ(class_at(t, -9.25, 1.0), '0');
}

// With stand_radius the unseen ground around each scan's origin (a hole in the floor
// under the robot, as a scanner leaves it) is filled on the scan frame's plane: free.
TEST(LiveTerrain, StandRadiusFillsTheGroundUnderEachScan) {
  auto classes = [](double radius) {
    LiveMap map;
    LiveTerrainParams p;
    p.elevation.cell_size = 0.1;
    p.traversability.robot.footprint_radius = 0.15;
    p.stand_radius = radius;
    LiveTerrain terrain(map, p);
    PointCloud floor;
    for (const Point3f& q : floor_and_wall().points)
      if (q.z() > 0.0f || std::hypot(q.x() - 1.0f, q.y() - 1.0f) > 0.35f) floor.points.push_back(q);
    PublishedScan r0;
    r0.index = 0;
    Transform T = Transform::Identity();
    T.translation() = Eigen::Vector3d(1.0, 1.0, 0.0);  // the scan frame's origin over the hole
    for (Point3f& q : floor.points) q -= Point3f(1.0f, 1.0f, 0.0f);  // the scan in its own frame
    map.add_scan(r0, floor, T);
    return nlohmann::json::parse(terrain.json());
  };
  EXPECT_EQ(class_at(classes(0.0), 1.05, 1.05), '0');  // under the robot: unseen
  EXPECT_EQ(class_at(classes(0.3), 1.05, 1.05), '1');  // filled on the base plane: free floor
  LiveTerrainParams bad;
  bad.stand_radius = -1.0;
  EXPECT_THROW(bad.validate(), InvalidArgument);
}

}  // namespace live_terrain_test
}  // namespace
