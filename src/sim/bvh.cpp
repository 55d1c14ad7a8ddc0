#include "rescuemap/sim/bvh.hpp"

#include <algorithm>
#include <array>

#include <Eigen/Geometry>

#include "rescuemap/core/error.hpp"

namespace rescuemap {

void BvhParams::validate() const {
  require_in_range("bvh.max_leaf_triangles", max_leaf_triangles, 1, 64);
  require_in_range("bvh.bins", bins, 2, 256);
}

namespace {
float half_area(const Eigen::Vector3f& lo, const Eigen::Vector3f& hi) {
  const Eigen::Vector3f d = (hi - lo).cwiseMax(0.0f);
  return d.x() * d.y() + d.y() * d.z() + d.z() * d.x();
}
constexpr float kInf = std::numeric_limits<float>::infinity();
}  // namespace

Bvh::Bvh(const TriangleMesh& mesh, const BvhParams& params) {
  params.validate();
  const std::size_t n = mesh.size();
  std::vector<std::uint32_t> ids(n);
  std::vector<Eigen::Vector3f> centroids(n), los(n), his(n);
  for (std::size_t i = 0; i < n; ++i) {
    ids[i] = static_cast<std::uint32_t>(i);
    const Eigen::Vector3f a = mesh.vertex(i, 0), b = mesh.vertex(i, 1), c = mesh.vertex(i, 2);
    los[i] = a.cwiseMin(b).cwiseMin(c);
    his[i] = a.cwiseMax(b).cwiseMax(c);
    centroids[i] = (a + b + c) / 3.0f;
  }
  if (n == 0) return;
  nodes_.reserve(2 * n);
  build(ids, centroids, los, his, 0, static_cast<std::uint32_t>(n), 1, params);
  tris_.reserve(n);
  for (std::uint32_t id : ids) {
    const Eigen::Vector3f a = mesh.vertex(id, 0), b = mesh.vertex(id, 1), c = mesh.vertex(id, 2);
    tris_.push_back(Tri{a, b - a, c - a, id});
  }
}

std::uint32_t Bvh::build(std::vector<std::uint32_t>& ids, std::vector<Eigen::Vector3f>& centroids,
                         std::vector<Eigen::Vector3f>& los, std::vector<Eigen::Vector3f>& his, std::uint32_t begin,
                         std::uint32_t end, int depth, const BvhParams& params) {
  depth_ = std::max(depth_, depth);
  const auto index = static_cast<std::uint32_t>(nodes_.size());
  nodes_.push_back(Node{});
  Eigen::Vector3f lo = Eigen::Vector3f::Constant(kInf), hi = Eigen::Vector3f::Constant(-kInf);
  Eigen::Vector3f clo = lo, chi = hi;
  for (std::uint32_t i = begin; i < end; ++i) {
    lo = lo.cwiseMin(los[ids[i]]);
    hi = hi.cwiseMax(his[ids[i]]);
    clo = clo.cwiseMin(centroids[ids[i]]);
    chi = chi.cwiseMax(centroids[ids[i]]);
  }
  nodes_[index].lo = lo;
  nodes_[index].hi = hi;
  const std::uint32_t count = end - begin;
  auto make_leaf = [&] {
    nodes_[index].first = begin;
    nodes_[index].count = count;
    return index;
  };
  if (count <= static_cast<std::uint32_t>(params.max_leaf_triangles)) return make_leaf();

  // Binned SAH over all three axes.
  const auto B = static_cast<std::size_t>(params.bins);
  float best_cost = kInf;
  int best_axis = -1;
  std::size_t best_split = 0;
  for (int axis = 0; axis < 3; ++axis) {
    const float extent = chi[axis] - clo[axis];
    if (extent <= 0.0f) continue;
    std::vector<std::uint32_t> bin_count(B, 0);
    std::vector<Eigen::Vector3f> blo(B, Eigen::Vector3f::Constant(kInf)), bhi(B, Eigen::Vector3f::Constant(-kInf));
    const float scale = static_cast<float>(B) / extent;
    for (std::uint32_t i = begin; i < end; ++i) {
      const std::uint32_t id = ids[i];
      auto b = static_cast<std::size_t>((centroids[id][axis] - clo[axis]) * scale);
      b = std::min(b, B - 1);
      ++bin_count[b];
      blo[b] = blo[b].cwiseMin(los[id]);
      bhi[b] = bhi[b].cwiseMax(his[id]);
    }
    // Sweep from the right to get the right-hand areas, then from the left.
    std::vector<float> right_area(B, 0.0f);
    std::vector<std::uint32_t> right_count(B, 0);
    Eigen::Vector3f rlo = Eigen::Vector3f::Constant(kInf), rhi = Eigen::Vector3f::Constant(-kInf);
    std::uint32_t rc = 0;
    for (std::size_t b = B - 1; b > 0; --b) {
      rlo = rlo.cwiseMin(blo[b]);
      rhi = rhi.cwiseMax(bhi[b]);
      rc += bin_count[b];
      right_area[b] = half_area(rlo, rhi);
      right_count[b] = rc;
    }
    Eigen::Vector3f llo = Eigen::Vector3f::Constant(kInf), lhi = Eigen::Vector3f::Constant(-kInf);
    std::uint32_t lc = 0;
    for (std::size_t b = 0; b + 1 < B; ++b) {
      llo = llo.cwiseMin(blo[b]);
      lhi = lhi.cwiseMax(bhi[b]);
      lc += bin_count[b];
      if (lc == 0 || right_count[b + 1] == 0) continue;
      const float cost = half_area(llo, lhi) * static_cast<float>(lc) +
                         right_area[b + 1] * static_cast<float>(right_count[b + 1]);
      if (cost < best_cost) {
        best_cost = cost;
        best_axis = axis;
        best_split = b;
      }
    }
  }
  std::uint32_t mid = begin;
  if (best_axis >= 0) {
    const float leaf_cost = half_area(lo, hi) * static_cast<float>(count);
    // Traversing a node costs about one triangle test: split only when it pays.
    if (best_cost + half_area(lo, hi) >= leaf_cost && count <= 16) return make_leaf();
    const float scale = static_cast<float>(B) / (chi[best_axis] - clo[best_axis]);
    const float c0 = clo[best_axis];
    const auto it = std::partition(ids.begin() + begin, ids.begin() + end, [&](std::uint32_t id) {
      auto b = static_cast<std::size_t>((centroids[id][best_axis] - c0) * scale);
      return std::min(b, B - 1) <= best_split;
    });
    mid = static_cast<std::uint32_t>(it - ids.begin());
  }
  if (mid == begin || mid == end) {
    // All centroids coincide (or binning failed): split by count.
    mid = begin + count / 2;
  }
  build(ids, centroids, los, his, begin, mid, depth + 1, params);
  const std::uint32_t right = build(ids, centroids, los, his, mid, end, depth + 1, params);
  nodes_[index].first = right;
  nodes_[index].count = 0;
  return index;
}

RayHit Bvh::intersect(const Eigen::Vector3f& origin, const Eigen::Vector3f& dir, float t_max, float t_min) const {
  RayHit hit;
  if (nodes_.empty()) return hit;
  const Eigen::Vector3f inv(1.0f / dir.x(), 1.0f / dir.y(), 1.0f / dir.z());
  float best = t_max;
  auto box_entry = [&](const Node& nd) {
    const Eigen::Vector3f t0 = (nd.lo - origin).cwiseProduct(inv);
    const Eigen::Vector3f t1 = (nd.hi - origin).cwiseProduct(inv);
    const float tn = std::max(t_min, t0.cwiseMin(t1).maxCoeff());
    const float tf = std::min(best, t0.cwiseMax(t1).minCoeff());
    return tn <= tf ? tn : kInf;
  };
  std::array<std::uint32_t, 64> stack{};
  std::size_t sp = 0;
  std::uint32_t node = 0;
  if (box_entry(nodes_[0]) == kInf) return hit;
  for (;;) {
    const Node& nd = nodes_[node];
    if (nd.count > 0) {
      for (std::uint32_t i = nd.first; i < nd.first + nd.count; ++i) {
        const Tri& tr = tris_[i];
        const Eigen::Vector3f pvec = dir.cross(tr.e2);
        const float det = tr.e1.dot(pvec);
        if (std::abs(det) < 1e-12f) continue;
        const float inv_det = 1.0f / det;
        const Eigen::Vector3f tvec = origin - tr.v0;
        const float u = tvec.dot(pvec) * inv_det;
        if (u < 0.0f || u > 1.0f) continue;
        const Eigen::Vector3f qvec = tvec.cross(tr.e1);
        const float v = dir.dot(qvec) * inv_det;
        if (v < 0.0f || u + v > 1.0f) continue;
        const float t = tr.e2.dot(qvec) * inv_det;
        if (t > t_min && t < best) {
          best = t;
          hit.t = t;
          hit.triangle = tr.id;
        }
      }
    } else {
      const std::uint32_t left = node + 1, right = nd.first;
      const float tl = box_entry(nodes_[left]);
      const float tr = box_entry(nodes_[right]);
      if (tl != kInf && tr != kInf) {
        const bool left_first = tl <= tr;
        node = left_first ? left : right;
        if (sp < stack.size()) stack[sp++] = left_first ? right : left;
        continue;
      }
      if (tl != kInf) {
        node = left;
        continue;
      }
      if (tr != kInf) {
        node = right;
        continue;
      }
    }
    // Pop, skipping nodes that are now farther than the best hit.
    bool found = false;
    while (sp > 0) {
      node = stack[--sp];
      if (box_entry(nodes_[node]) != kInf) {
        found = true;
        break;
      }
    }
    if (!found) break;
  }
  return hit;
}

}  // namespace rescuemap
