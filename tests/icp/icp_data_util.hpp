#pragma once
// Shared helpers of the real-data ICP tests: loading, subsampling, perturbed
// starts, pose errors.

#include <cmath>
#include <filesystem>
#include <memory>
#include <numbers>
#include <random>
#include <string>
#include <vector>

#include "rescuemap/core/rotation.hpp"
#include "rescuemap/core/transform.hpp"
#include "rescuemap/icp/icp.hpp"
#include "rescuemap/icp/normals.hpp"
#include "rescuemap/io/cloud_io.hpp"
#include "rescuemap/search/factory.hpp"

namespace rescuemap::testing {

inline std::vector<Point3f> every_nth(const std::vector<Point3f>& pts, std::size_t n) {
  std::vector<Point3f> out;
  for (std::size_t i = 0; i < pts.size(); i += n) out.push_back(pts[i]);
  return out;
}

inline Eigen::Vector3d centroid(std::span<const Point3f> pts) {
  Eigen::Vector3d c = Eigen::Vector3d::Zero();
  for (const auto& p : pts) c += p.cast<double>();
  return c / static_cast<double>(pts.size());
}

// T_true composed with a random rotation of exactly `deg` degrees about the
// source centroid and a random translation of exactly `m` metres (random axes).
inline Transform perturbed(const Transform& T_true, const Eigen::Vector3d& source_centroid, double deg, double m,
                           std::mt19937_64& rng) {
  std::normal_distribution<double> g(0.0, 1.0);
  const Eigen::Vector3d axis = Eigen::Vector3d(g(rng), g(rng), g(rng)).normalized();
  const Eigen::Vector3d dir = Eigen::Vector3d(g(rng), g(rng), g(rng)).normalized();
  const Eigen::Matrix3d R = rotation_from_rotation_vector(axis * deg * std::numbers::pi / 180.0);
  const Transform delta = make_transform(R, source_centroid - R * source_centroid + m * dir);
  return T_true * delta;
}

inline double angle_deg(const Transform& a, const Transform& b) {
  return rotation_angle(a.inverse() * b) * 180.0 / std::numbers::pi;
}
inline double trans_m(const Transform& a, const Transform& b) { return (a.translation() - b.translation()).norm(); }

// A target ready for icp(): owns the points and the index.
struct OwnedTarget {
  std::vector<Point3f> points;
  std::unique_ptr<NearestNeighborIndex> index;
  RegistrationTarget view() const {
    RegistrationTarget t;
    t.index = index.get();
    t.points = points;
    return t;
  }
};
inline OwnedTarget make_target(std::vector<Point3f> pts, const std::string& backend = "kdtree") {
  OwnedTarget t;
  t.points = std::move(pts);
  t.index = make_nn_index(backend);
  t.index->build(t.points);
  return t;
}

// Median nearest-neighbour distance of the source moved by T onto the target (m).
inline double median_nn(const OwnedTarget& target, std::span<const Point3f> source, const Transform& T) {
  std::vector<Point3f> moved(source.begin(), source.end());
  transform_in_place(T, moved);
  std::vector<Neighbor> nn(moved.size());
  target.index->nearest_batch(moved, std::numeric_limits<float>::infinity(), nn, 1);
  std::vector<float> d;
  for (const auto& n : nn) d.push_back(std::sqrt(n.sq_dist));
  std::nth_element(d.begin(), d.begin() + static_cast<std::ptrdiff_t>(d.size() / 2), d.end());
  return d[d.size() / 2];
}

}  // namespace rescuemap::testing
