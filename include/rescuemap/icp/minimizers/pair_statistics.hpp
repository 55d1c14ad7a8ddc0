#pragma once
// Sufficient statistics of weighted point pairs (m_i, d_i, w_i) for the
// closed-form point-to-point minimisers: Σw, Σw·m, Σw·d and Σw·d·mᵀ, all in
// double and relative to fixed reference points (ref_m, ref_d), so that pairs
// far from the frame origin do not lose precision in the sums. Every
// minimiser of Σ w_i ‖m_i − (R·d_i + t)‖² that rotation and translation can be
// separated for (Arun, Horn, Walker) needs nothing more.
//
// Statistics are additive: the ICP loop accumulates fixed blocks of pairs and
// merges the blocks in a fixed order, so the sums (and the pose) do not depend
// on the thread count.

#include <cstddef>

#include <Eigen/Core>

namespace rescuemap {

struct PairStatistics {
  Eigen::Vector3d ref_m = Eigen::Vector3d::Zero();  // reference point subtracted from every m
  Eigen::Vector3d ref_d = Eigen::Vector3d::Zero();  // reference point subtracted from every d
  std::size_t count = 0;                             // pairs added (any weight)
  double sum_w = 0.0;
  Eigen::Vector3d sum_wm = Eigen::Vector3d::Zero();  // Σ w (m − ref_m)
  Eigen::Vector3d sum_wd = Eigen::Vector3d::Zero();  // Σ w (d − ref_d)
  Eigen::Matrix3d sum_wdm = Eigen::Matrix3d::Zero(); // Σ w (d − ref_d)(m − ref_m)ᵀ

  PairStatistics() = default;
  PairStatistics(const Eigen::Vector3d& reference_m, const Eigen::Vector3d& reference_d)
      : ref_m(reference_m), ref_d(reference_d) {}

  void add(const Eigen::Vector3d& m, const Eigen::Vector3d& d, double w = 1.0) {
    const Eigen::Vector3d mm = m - ref_m;
    const Eigen::Vector3d dd = d - ref_d;
    ++count;
    sum_w += w;
    sum_wm += w * mm;
    sum_wd += w * dd;
    sum_wdm.noalias() += (w * dd) * mm.transpose();
  }
  // Adds another block with the same reference points (throws InvalidArgument otherwise).
  void merge(const PairStatistics& other);

  // Weighted centroids relative to the references (sum_w must be > 0).
  Eigen::Vector3d centroid_m() const { return sum_wm / sum_w; }
  Eigen::Vector3d centroid_d() const { return sum_wd / sum_w; }
  // Σ w (d − d̄)(m − m̄)ᵀ: Arun's H, the transpose of Horn's M.
  Eigen::Matrix3d cross_covariance() const {
    return sum_wdm - sum_wd * sum_wm.transpose() / sum_w;
  }
};

}  // namespace rescuemap
