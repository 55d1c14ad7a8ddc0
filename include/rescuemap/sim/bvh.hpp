#pragma once
// A bounding volume hierarchy over a triangle mesh for ray casting.
//
// Built top-down with the binned surface area heuristic (Wald 2007, "On fast
// construction of SAH-based bounding volume hierarchies"); traversed with a
// small stack, nearer child first, slab test for boxes (Williams et al. 2005)
// and Möller-Trumbore (1997) for triangles. For a rescue arena (a few thousand
// triangles) this is all Embree would give us, without the dependency.

#include <cstdint>
#include <limits>
#include <vector>

#include <Eigen/Core>

#include "rescuemap/sim/mesh.hpp"

namespace rescuemap {

struct RayHit {
  float t = std::numeric_limits<float>::infinity();  // distance along the (unit) direction; inf = miss
  std::uint32_t triangle = 0;
  bool hit() const { return t < std::numeric_limits<float>::infinity(); }
};

struct BvhParams {
  int max_leaf_triangles = 4;  // [1, 64]
  int bins = 16;               // SAH bins per axis, [2, 256]
  void validate() const;
};

class Bvh {
 public:
  Bvh() = default;
  // Keeps a copy of the triangles' vertices (the mesh may go away).
  explicit Bvh(const TriangleMesh& mesh, const BvhParams& params = {});

  // Nearest hit with t in (t_min, t_max). `dir` must be unit length for t to be a distance.
  RayHit intersect(const Eigen::Vector3f& origin, const Eigen::Vector3f& dir,
                   float t_max = std::numeric_limits<float>::infinity(), float t_min = 1e-5f) const;

  std::size_t num_nodes() const { return nodes_.size(); }
  std::size_t num_triangles() const { return tris_.size(); }
  int depth() const { return depth_; }

 private:
  struct Node {
    Eigen::Vector3f lo, hi;
    std::uint32_t first = 0;  // leaf: first triangle; inner: right child (left child is this + 1)
    std::uint32_t count = 0;  // triangles in a leaf, 0 for inner nodes
  };
  struct Tri {
    Eigen::Vector3f v0, e1, e2;  // v0 and the two edges, precomputed for Möller-Trumbore
    std::uint32_t id;
  };
  std::uint32_t build(std::vector<std::uint32_t>& ids, std::vector<Eigen::Vector3f>& centroids,
                      std::vector<Eigen::Vector3f>& los, std::vector<Eigen::Vector3f>& his, std::uint32_t begin,
                      std::uint32_t end, int depth, const BvhParams& params);

  std::vector<Node> nodes_;
  std::vector<Tri> tris_;
  int depth_ = 0;
};

}  // namespace rescuemap
