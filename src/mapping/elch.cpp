#include "rescuemap/mapping/elch.hpp"

#include <cmath>
#include <string>

#include "rescuemap/core/error.hpp"
#include "rescuemap/core/rotation.hpp"

namespace rescuemap {

namespace {
// C_f as above: rotation ΔR^f about pivot p, then the shift f·d.
Transform partial(const Eigen::Vector3d& rotvec, const Eigen::Vector3d& pivot, const Eigen::Vector3d& d, double f) {
  const Eigen::Matrix3d Rf = rotation_from_rotation_vector(f * rotvec);
  return make_transform(Rf, pivot - Rf * pivot + f * d);
}
}  // namespace

void distribute_loop_error(std::span<Transform> poses, std::span<const int> loop, std::span<const double> step_weights,
                           const Transform& T_map_last_new, std::span<const int> after) {
  if (loop.size() < 2) throw InvalidArgument("distribute_loop_error: a loop needs at least two scans");
  if (step_weights.size() != loop.size())
    throw InvalidArgument("distribute_loop_error: one weight per loop scan is needed");
  auto check = [&](int k) {
    if (k < 0 || static_cast<std::size_t>(k) >= poses.size())
      throw InvalidArgument("distribute_loop_error: scan " + std::to_string(k) + " is not in [0, " +
                            std::to_string(poses.size()) + ")");
  };
  double total = 0.0;
  for (std::size_t k = 0; k < loop.size(); ++k) {
    check(loop[k]);
    if (k > 0) {
      if (!(step_weights[k] > 0.0) || !std::isfinite(step_weights[k]))
        throw InvalidArgument("distribute_loop_error: step weights must be finite and > 0");
      total += step_weights[k];
    }
  }
  for (int k : after) check(k);
  const Transform& T_old = poses[static_cast<std::size_t>(loop.back())];
  const Transform C = T_map_last_new * T_old.inverse();
  const Eigen::Vector3d pivot = poses[static_cast<std::size_t>(loop.front())].translation();
  const Eigen::Vector3d rotvec = rotation_vector_from_rotation(C.linear());
  // C·x = ΔR x + c = ΔR (x − p) + p + d  ⇒  d = c + ΔR p − p.
  const Eigen::Vector3d d = C.translation() + C.linear() * pivot - pivot;
  double acc = 0.0;
  for (std::size_t k = 1; k < loop.size(); ++k) {
    acc += step_weights[k];
    const double f = k + 1 == loop.size() ? 1.0 : acc / total;
    Transform& T = poses[static_cast<std::size_t>(loop[k])];
    T = partial(rotvec, pivot, d, f) * T;
  }
  for (int k : after) poses[static_cast<std::size_t>(k)] = C * poses[static_cast<std::size_t>(k)];
  // The last scan lands exactly where the edge says (f = 1 is C itself, up to rounding).
  poses[static_cast<std::size_t>(loop.back())] = T_map_last_new;
}

}  // namespace rescuemap
