#include "rescuemap/mapping/rejection.hpp"

#include <cmath>

#include <sstream>

#include "rescuemap/core/error.hpp"
#include "rescuemap/mapping/mapper_schema.hpp"

namespace rescuemap {

namespace {
// Four digits, more where the value would read as the bound ("0.3 < 0.3" for 0.29998).
std::string describe(const char* what, double value, const char* op, double bound, const char* unit) {
  auto text = [](double v, int digits) {
    std::ostringstream s;
    s.precision(digits);
    s << v;
    return s.str();
  };
  int digits = 4;
  while (digits < 17 && value != bound && text(value, digits) == text(bound, digits)) ++digits;
  return std::string(what) + text(value, digits) + op + text(bound, 4) + unit;
}
}  // namespace

void RejectionParams::validate() const { config::check(rejection_schema(), *this, "rejection."); }

std::optional<std::string> check_odometry_jump(const Transform& T_odom_prev, const Transform& T_odom_cur,
                                               const RejectionParams& params) {
  const Transform step = T_odom_prev.inverse() * T_odom_cur;
  const double t = translation_norm(step);
  const double r = rotation_angle(step) * 180.0 / M_PI;
  if (!std::isfinite(t) || !std::isfinite(r)) return std::string("odometry pose is not finite");
  if (t > params.max_jump_translation)
    return describe("odometry jump ", t, " m > ", params.max_jump_translation, " m");
  if (r > params.max_jump_rotation_deg)
    return describe("odometry jump ", r, " deg > ", params.max_jump_rotation_deg, " deg");
  return std::nullopt;
}

std::optional<std::string> check_inlier_ratio(double inlier_ratio, const RejectionParams& params) {
  if (!passes_inlier_ratio(inlier_ratio, params))
    return describe("correspondence share ", inlier_ratio, " < ", params.min_inlier_ratio, "");
  return std::nullopt;
}

}  // namespace rescuemap
