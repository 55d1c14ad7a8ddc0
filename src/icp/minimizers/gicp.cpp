#include "rescuemap/icp/minimizers/gicp.hpp"

#include <string>

#include <Eigen/LU>

#include "rescuemap/core/error.hpp"

namespace rescuemap {

void GicpStatistics::merge(const GicpStatistics& o) {
  if (o.ref != ref) throw InvalidArgument("GicpStatistics::merge: blocks have different reference points");
  count += o.count;
  sum_w += o.sum_w;
  cost += o.cost;
  JtJ += o.JtJ;
  Jtr += o.Jtr;
}

Eigen::Matrix3d gicp_information(const Eigen::Matrix3d& C_m, const Eigen::Matrix3d& C_d, const Eigen::Matrix3d& R) {
  const Eigen::Matrix3d C = C_m + R * C_d * R.transpose();
  Eigen::Matrix3d info;
  bool invertible = false;
  double det = 0.0;
  C.computeInverseAndDetWithCheck(info, det, invertible, 1e-30);
  return invertible && info.allFinite() ? info : Eigen::Matrix3d::Identity();
}

MinimizerResult minimize_gicp(const GicpStatistics& s) {
  return detail::solve_linearised_step(s.count, 3, s.sum_w, s.JtJ, s.Jtr, s.ref, "GICP");
}

MinimizerResult minimize_gicp_pairs(std::span<const Eigen::Vector3d> m, std::span<const Eigen::Vector3d> d,
                                    std::span<const Eigen::Matrix3d> C_m, std::span<const Eigen::Matrix3d> C_d,
                                    std::span<const double> weights) {
  if (m.size() != d.size() || C_m.size() != m.size() || C_d.size() != m.size())
    throw InvalidArgument("minimize_gicp_pairs: sizes differ (" + std::to_string(m.size()) + " model, " +
                          std::to_string(d.size()) + " data, " + std::to_string(C_m.size()) + " + " +
                          std::to_string(C_d.size()) + " covariances)");
  if (!weights.empty() && weights.size() != m.size())
    throw InvalidArgument("minimize_gicp_pairs: " + std::to_string(weights.size()) + " weights for " +
                          std::to_string(m.size()) + " pairs");
  Eigen::Vector3d c = Eigen::Vector3d::Zero();
  for (const auto& p : d) c += p;
  if (!d.empty()) c /= static_cast<double>(d.size());
  GicpStatistics s(c);
  for (std::size_t i = 0; i < m.size(); ++i)
    s.add(m[i], d[i], gicp_information(C_m[i], C_d[i], Eigen::Matrix3d::Identity()), weights.empty() ? 1.0 : weights[i]);
  return minimize_gicp(s);
}

}  // namespace rescuemap
