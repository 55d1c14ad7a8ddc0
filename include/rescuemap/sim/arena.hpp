#pragma once
// A RoboCup Rescue style arena, generated deterministically from a seed.
//
// Default layout: the thesis's evaluation arena (SYSTEM.md §8). In the middle
// two closed blocks with a stepfield between them; around them a rectangular
// path path_width wide inside the outer walls; on the south long side 15° ramps
// placed sideways (the robot crosses them rolled), on the north long side four
// 15° ramps meeting pairwise at a ridge (the robot drives up and down them).
// Options: a steep (30°) ridge on the east side, stairs instead of the
// stepfield leading to a second level on top of the east block, a pit and a
// stair step in the west lane (RoboCup Rescue terrain elements), and fiducials
// (small cubes on the walls whose visibility in a map can be scored).
// Clutter boxes against the walls give the corridors structure along their axis.
//
// World frame: metres, x east along the long side, y north, z up; the middle
// region spans [0, middle_length] × [0, block_width].

#include <cstdint>
#include <memory>
#include <vector>

#include <Eigen/Core>

#include "rescuemap/core/point_cloud.hpp"
#include "rescuemap/core/transform.hpp"
#include "rescuemap/sim/bvh.hpp"
#include "rescuemap/sim/mesh.hpp"

namespace rescuemap {

struct ArenaParams {
  double path_width = 1.20;        // m, lane between blocks and outer walls
  double block_length = 2.4;       // m, each block along x
  double block_width = 2.4;        // m, blocks along y (= middle region width)
  double stepfield_length = 1.2;   // m, between the blocks
  double wall_height = 1.2;        // m
  double wall_thickness = 0.05;    // m
  double ramp_deg = 15.0;          // slope of the sideways and ridge ramps
  double ramp_length = 1.2;        // m, one ramp panel along the lane
  bool sideways_ramps = true;      // south side
  bool ridge_ramps = true;         // north side, four ramps meeting pairwise
  bool steep_ramps = false;        // a 30° ridge on the east side
  double steep_ramp_deg = 30.0;
  bool stairs = false;             // stairs instead of the stepfield, up to the east block's roof
  bool second_level = false;       // railing and objects on the east block's roof
  double stepfield_cell = 0.2;     // m, post size
  double stepfield_max_height = 0.3;  // m
  bool pit_and_step = false;       // west lane: a pit against the outer wall and a stair step across the lane
  double pit_depth = 0.30;         // m
  double stair_step_height = 0.10; // m, a platform the robot climbs up and down
  int clutter_boxes = 24;          // against the walls, seeded
  int fiducials = 8;               // cubes on the walls, seeded
  double fiducial_size = 0.10;     // m, cube edge

  void validate() const;
  double middle_length() const { return 2.0 * block_length + stepfield_length; }
};

struct Fiducial {
  Eigen::Vector3d front_center;  // centre of the face that looks into the lane
  Eigen::Vector3d normal;        // unit, out of that face
  double half_size = 0.05;       // m
};

// An xy rectangle where the floor is not flat (ramps, stepfield, stairs):
// odometry slips more there.
struct RoughZone {
  Eigen::Vector2d lo, hi;
  bool contains(const Eigen::Vector2d& p) const {
    return p.x() >= lo.x() && p.x() <= hi.x() && p.y() >= lo.y() && p.y() <= hi.y();
  }
};

struct Arena {
  ArenaParams params;
  TriangleMesh mesh;
  Bvh bvh;
  std::vector<Eigen::Vector2d> loop;  // lane centre line, closed polygon (counter-clockwise), m
  std::vector<Fiducial> fiducials;
  std::vector<RoughZone> rough;

  // Distance to the first surface along a unit ray, +infinity if none within t_max.
  double cast(const Eigen::Vector3d& origin, const Eigen::Vector3d& dir, double t_max) const;
  // Height of the topmost surface below z_from at (x, y); -infinity if none.
  double ground_height(double x, double y, double z_from = 3.0) const;
  bool in_rough_zone(const Eigen::Vector2d& p) const;
};

Arena build_arena(const ArenaParams& params, std::uint64_t seed);

// Fiducial visibility in a map (world frame): a fiducial counts as seen when at
// least min_points map points lie on its front face (within tolerance of the
// face plane, inside the face's square).
struct FiducialScore {
  std::vector<std::size_t> points;  // per fiducial
  std::size_t seen = 0;
};
FiducialScore score_fiducials(const Arena& arena, const PointCloud& map_world, double tolerance = 0.02,
                              std::size_t min_points = 5);

// Distance from p to the nearest arena surface (brute force over the
// triangles: for tests and diagnostics, not for inner loops).
double distance_to_arena(const Arena& arena, const Eigen::Vector3f& p);

}  // namespace rescuemap
