#include "rescuemap/eval/trajectory_error.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <string>

#include <Eigen/SVD>

#include "rescuemap/core/error.hpp"

namespace rescuemap {

namespace {

constexpr double kDegPerRad = 180.0 / std::numbers::pi;

}  // namespace

Association association_from_name(const std::string& name) {
  if (name == "index") return Association::kIndex;
  if (name == "timestamp") return Association::kTimestamp;
  throw InvalidArgument("association '" + name + "' is unknown (allowed: index, timestamp)");
}

std::string association_name(Association a) { return a == Association::kIndex ? "index" : "timestamp"; }

Alignment alignment_from_name(const std::string& name) {
  if (name == "none") return Alignment::kNone;
  if (name == "se3") return Alignment::kSe3;
  throw InvalidArgument("alignment '" + name + "' is unknown (allowed: none, se3)");
}

std::string alignment_name(Alignment a) { return a == Alignment::kNone ? "none" : "se3"; }

void TrajectoryErrorParams::validate() const {
  require_in_range("max_time_diff", max_time_diff, 0.0, 1e6);
  require_in_range("rpe_delta", rpe_delta, 1, 1e6);
}

std::vector<PosePair> associate_by_index(std::size_t n_estimate, std::size_t n_reference) {
  std::vector<PosePair> pairs(std::min(n_estimate, n_reference));
  for (std::size_t i = 0; i < pairs.size(); ++i) pairs[i] = {i, i};
  return pairs;
}

std::vector<PosePair> associate_by_timestamp(std::span<const double> estimate_stamps,
                                             std::span<const double> reference_stamps, double max_time_diff) {
  require_in_range("max_time_diff", max_time_diff, 0.0, 1e6);
  for (double t : estimate_stamps)
    if (!std::isfinite(t)) throw InvalidArgument("associate_by_timestamp: estimate has a non-finite timestamp");
  for (double t : reference_stamps)
    if (!std::isfinite(t)) throw InvalidArgument("associate_by_timestamp: reference has a non-finite timestamp");

  // Reference indices sorted by time, for a binary search per estimate stamp.
  std::vector<std::size_t> order(reference_stamps.size());
  for (std::size_t j = 0; j < order.size(); ++j) order[j] = j;
  std::stable_sort(order.begin(), order.end(),
                   [&](std::size_t a, std::size_t b) { return reference_stamps[a] < reference_stamps[b]; });

  // Candidates: every estimate pose with each reference pose within max_time_diff.
  struct Candidate {
    double dt;
    std::size_t est, ref;
  };
  std::vector<Candidate> candidates;
  for (std::size_t i = 0; i < estimate_stamps.size(); ++i) {
    const double t = estimate_stamps[i];
    auto it = std::lower_bound(order.begin(), order.end(), t - max_time_diff,
                               [&](std::size_t j, double v) { return reference_stamps[j] < v; });
    for (; it != order.end() && reference_stamps[*it] <= t + max_time_diff; ++it)
      candidates.push_back({std::abs(reference_stamps[*it] - t), i, *it});
  }
  // Greedy one-to-one matching, closest pairs first (ties: lower indices first,
  // so the result does not depend on the sort's stability).
  std::sort(candidates.begin(), candidates.end(), [](const Candidate& a, const Candidate& b) {
    if (a.dt != b.dt) return a.dt < b.dt;
    if (a.est != b.est) return a.est < b.est;
    return a.ref < b.ref;
  });
  std::vector<bool> est_used(estimate_stamps.size(), false), ref_used(reference_stamps.size(), false);
  std::vector<PosePair> pairs;
  for (const Candidate& c : candidates) {
    if (est_used[c.est] || ref_used[c.ref]) continue;
    est_used[c.est] = ref_used[c.ref] = true;
    pairs.push_back({c.est, c.ref});
  }
  std::sort(pairs.begin(), pairs.end(),
            [](const PosePair& a, const PosePair& b) { return a.estimate_index < b.estimate_index; });
  return pairs;
}

Transform align_umeyama(const Eigen::Matrix3Xd& src, const Eigen::Matrix3Xd& dst) {
  if (src.cols() != dst.cols())
    throw InvalidArgument("align_umeyama: " + std::to_string(src.cols()) + " source points but " +
                          std::to_string(dst.cols()) + " destination points");
  if (src.cols() < 3)
    throw InvalidArgument("align_umeyama: needs at least 3 corresponding points, got " +
                          std::to_string(src.cols()));
  const double n = static_cast<double>(src.cols());
  const Eigen::Vector3d mu_src = src.rowwise().sum() / n;  // Umeyama eq. 34
  const Eigen::Vector3d mu_dst = dst.rowwise().sum() / n;  // eq. 35
  // Cross-covariance Σ_xy = 1/n Σ (y_i − μ_y)(x_i − μ_x)ᵀ (eq. 38), x = src, y = dst.
  const Eigen::Matrix3d sigma = (dst.colwise() - mu_dst) * (src.colwise() - mu_src).transpose() / n;
  Eigen::JacobiSVD<Eigen::Matrix3d> svd(sigma, Eigen::ComputeFullU | Eigen::ComputeFullV);
  // S = diag(1, 1, det(U)det(V)) turns a reflection into the closest rotation (eq. 39, 43).
  Eigen::Vector3d s(1.0, 1.0, 1.0);
  if (svd.matrixU().determinant() * svd.matrixV().determinant() < 0.0) s(2) = -1.0;
  const Eigen::Matrix3d R = svd.matrixU() * s.asDiagonal() * svd.matrixV().transpose();  // eq. 40
  const Eigen::Vector3d t = mu_dst - R * mu_src;                                          // eq. 41 with c = 1
  return make_transform(R, t);
}

ErrorStats error_stats(std::vector<double> values) {
  ErrorStats s;
  if (values.empty()) return s;
  double sum = 0.0, sum_sq = 0.0;
  for (double v : values) {
    sum += v;
    sum_sq += v * v;
    s.max = std::max(s.max, v);
  }
  const double n = static_cast<double>(values.size());
  s.mean = sum / n;
  s.rmse = std::sqrt(sum_sq / n);
  const std::size_t mid = values.size() / 2;
  std::nth_element(values.begin(), values.begin() + static_cast<std::ptrdiff_t>(mid), values.end());
  s.median = values[mid];
  if (values.size() % 2 == 0) {
    const double lower = *std::max_element(values.begin(), values.begin() + static_cast<std::ptrdiff_t>(mid));
    s.median = 0.5 * (s.median + lower);
  }
  return s;
}

TrajectoryErrorResult trajectory_error(std::span<const Transform> estimate, std::span<const Transform> reference,
                                       std::vector<PosePair> pairs, const TrajectoryErrorParams& params) {
  params.validate();
  if (pairs.empty())
    throw InvalidArgument("trajectory_error: no associated poses (estimate has " + std::to_string(estimate.size()) +
                          ", reference " + std::to_string(reference.size()) +
                          "; with timestamp association check the stamps and max_time_diff)");
  for (const PosePair& p : pairs)
    if (p.estimate_index >= estimate.size() || p.reference_index >= reference.size())
      throw InvalidArgument("trajectory_error: pair (" + std::to_string(p.estimate_index) + ", " +
                            std::to_string(p.reference_index) + ") is out of range");

  TrajectoryErrorResult r;
  r.estimate_poses = estimate.size();
  r.reference_poses = reference.size();

  if (params.alignment == Alignment::kSe3) {
    if (pairs.size() < 3)
      throw InvalidArgument("trajectory_error: se3 alignment needs at least 3 associated poses, got " +
                            std::to_string(pairs.size()));
    Eigen::Matrix3Xd src(3, static_cast<Eigen::Index>(pairs.size()));
    Eigen::Matrix3Xd dst(3, static_cast<Eigen::Index>(pairs.size()));
    for (std::size_t k = 0; k < pairs.size(); ++k) {
      src.col(static_cast<Eigen::Index>(k)) = estimate[pairs[k].estimate_index].translation();
      dst.col(static_cast<Eigen::Index>(k)) = reference[pairs[k].reference_index].translation();
    }
    r.T_reference_estimate = align_umeyama(src, dst);
  }

  // ATE (Sturm et al. 2012, eq. 5-6).
  std::vector<double> rot_deg;
  r.ate_trans_per_pair.reserve(pairs.size());
  rot_deg.reserve(pairs.size());
  for (const PosePair& p : pairs) {
    const Transform E = reference[p.reference_index].inverse() * r.T_reference_estimate * estimate[p.estimate_index];
    r.ate_trans_per_pair.push_back(translation_norm(E));
    rot_deg.push_back(rotation_angle(E) * kDegPerRad);
  }
  r.ate_trans = error_stats(r.ate_trans_per_pair);
  r.ate_rot = error_stats(std::move(rot_deg));

  // RPE over associated pairs k and k + delta (eq. 1-3).
  std::vector<double> rpe_t, rpe_r;
  const auto delta = static_cast<std::size_t>(params.rpe_delta);
  for (std::size_t k = 0; k + delta < pairs.size(); ++k) {
    const PosePair& a = pairs[k];
    const PosePair& b = pairs[k + delta];
    const Transform dq = reference[a.reference_index].inverse() * reference[b.reference_index];
    const Transform dp = estimate[a.estimate_index].inverse() * estimate[b.estimate_index];
    const Transform E = dq.inverse() * dp;
    rpe_t.push_back(translation_norm(E));
    rpe_r.push_back(rotation_angle(E) * kDegPerRad);
  }
  r.rpe_pairs = rpe_t.size();
  r.rpe_trans = error_stats(std::move(rpe_t));
  r.rpe_rot = error_stats(std::move(rpe_r));
  r.pairs = std::move(pairs);
  return r;
}

TrajectoryErrorResult trajectory_error(std::span<const Transform> estimate, std::span<const double> estimate_stamps,
                                       std::span<const Transform> reference, std::span<const double> reference_stamps,
                                       const TrajectoryErrorParams& params) {
  params.validate();
  std::vector<PosePair> pairs;
  if (params.association == Association::kIndex) {
    pairs = associate_by_index(estimate.size(), reference.size());
  } else {
    if (estimate_stamps.size() != estimate.size() || reference_stamps.size() != reference.size())
      throw InvalidArgument("trajectory_error: timestamp association needs one stamp per pose (estimate " +
                            std::to_string(estimate_stamps.size()) + "/" + std::to_string(estimate.size()) +
                            ", reference " + std::to_string(reference_stamps.size()) + "/" +
                            std::to_string(reference.size()) + ")");
    pairs = associate_by_timestamp(estimate_stamps, reference_stamps, params.max_time_diff);
  }
  return trajectory_error(estimate, reference, std::move(pairs), params);
}

}  // namespace rescuemap
