#pragma once
// Dynamic points: points of one scan that the beams of other scans pass straight
// through. A person walking behind the robot, a car that drives off: seen in one
// scan, gone in the next, and in a map that pools all scans they stay as
// obstacles that are not there (on hannover1, the people following the robot left a
// blocked disc around many scan stops; docs/terrain.md).
//
// The idea is the Peopleremover of Schauer & Nüchter ("The Peopleremover: removing
// dynamic objects from 3-D point cloud data by traversing a voxel occupancy grid",
// RA-L 3(3), 2018, part of 3DTK): space a beam of scan B traverses was empty when B
// was taken, so what scan A saw there was not there at B's time. Instead of
// marking whole voxels free, a beam here must cross the *surface* a point lies on:
// each point is a small disc on its local plane (normal from its own scan's
// neighbours, Hoppe et al. 1992), and a beam of another scan counts against it only
// if it
//   - starts in front of that plane and ends behind it, both by `behind_margin`
//     (beyond range noise and the scans' registration error: a beam that ends on the
//     ground a few cm below another scan's ground does not "see through" it),
//   - crosses the plane within the point's disc (its sample spacing: the distance to
//     its 4th-nearest neighbour, at most `disc_radius`), and
//   - crosses it at an angle of at least `min_incidence_deg` (a beam that grazes the
//     ground or a wall passes close to the points there without passing through).
// A point crossed by the beams of `min_scans` other scans is dynamic. The ground, seen
// at grazing angles from every stop, is never crossed steeply; a person seen by one
// scan is crossed by the near-horizontal beams of the scans before and after.
//
// Cost: each beam walks the voxels from its origin to its end (Amanatides & Woo,
// Eurographics 1987), testing only the points in the voxels it passes.

#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

#include <Eigen/Core>

#include "rescuemap/core/point_cloud.hpp"

namespace rescuemap {

struct DynamicPointsParams {
  double voxel_size = 0.1;         // m, the grid in which beams meet points, [0.01, 10]
  double disc_radius = 0.1;        // m, the largest disc a point stands for (else its sample spacing), [0.005, 10]
  double behind_margin = 0.2;      // m, the beam must start in front of and end behind the plane by this, [0, 100]
  double min_incidence_deg = 20.0; // deg, flatter crossings do not count, [1, 90]
  int min_scans = 2;               // other scans whose beams must cross a point, [1, 100000]
  // m: a beam is walked this far from its origin (its end still decides what is behind a
  // plane), so that a return kilometres away costs no more than one at this range, [0.1, 10000]
  double max_beam_length = 40.0;
  int normal_k = 20;               // neighbours for a point's normal (its own scan), [3, 1000]
  double normal_max_dist = 0.5;    // m, neighbours farther away are ignored for the normal, [0.001, 100]
  // A neighbourhood is a plane when its middle principal variance is at least
  // min_planarity of the largest (not a line) and its smallest at most max_flatness
  // of the middle (flat); other points get no normal and are never marked.
  double min_planarity = 0.05;  // [0, 1]
  double max_flatness = 0.1;    // [0, 1]
  int threads = 1;                 // explicit; the result does not depend on it
  void validate() const;           // throws InvalidArgument naming the field and its range
};

// One scan in the map frame and the sensor origin its beams start from.
struct ScanBeams {
  std::span<const Point3f> points;
  Eigen::Vector3d origin = Eigen::Vector3d::Zero();
};

struct DynamicPointsResult {
  std::vector<std::vector<std::uint8_t>> dynamic;  // per scan, per point: 1 = crossed by min_scans other scans
  std::vector<std::size_t> removed_per_scan;
  std::size_t points = 0, removed = 0;
  std::size_t beams_traced = 0, crossings = 0;  // beams walked; (beam, point) crossings found
};

// Marks the dynamic points of `scans` (each against the beams of all others).
// Fewer than two scans: nothing is dynamic. Non-finite points are never marked and
// cast no beam; a scan with a non-finite origin casts none either.
DynamicPointsResult find_dynamic_points(std::span<const ScanBeams> scans, const DynamicPointsParams& params);

}  // namespace rescuemap
