// Trajectory files. TUM RGB-D benchmark format (Sturm et al., IROS 2012),
// KITTI odometry poses (Geiger et al., CVPR 2012 devkit), Stanford bun.conf.

#include "rescuemap/io/trajectory_io.hpp"

#include <array>
#include <cmath>
#include <optional>

#include "detail/text.hpp"
#include "rescuemap/core/error.hpp"
#include "rescuemap/core/rotation.hpp"

namespace rescuemap {

namespace {

using io_detail::LineCursor;

// Numbers of one line into v (at most N); returns the count; fails on a non-number.
template <std::size_t N>
std::size_t line_numbers(LineCursor& cur, std::string_view line, std::array<double, N>& v) {
  std::size_t n = 0;
  std::string_view tok;
  while (io_detail::next_token(line, tok)) {
    double x = 0;
    if (!io_detail::parse_number(tok, x)) cur.fail("not a number: " + io_detail::quote(tok));
    if (!std::isfinite(x)) cur.fail("non-finite number " + io_detail::quote(tok));
    if (n < N) v[n] = x;
    ++n;
  }
  return n;
}

Eigen::Quaterniond unit_quaternion(LineCursor& cur, double w, double x, double y, double z) {
  Eigen::Quaterniond q(w, x, y, z);
  const double norm = q.norm();
  if (!(norm > 1e-6)) cur.fail("quaternion has zero length");
  if (std::abs(norm - 1.0) > 1e-2) cur.fail("quaternion is not unit length (|q| = " + std::to_string(norm) + ")");
  q.normalize();
  return q;
}

bool is_content(std::string_view line, std::string_view& first) {
  std::string_view probe = line;
  return io_detail::next_token(probe, first) && first.front() != '#';
}

}  // namespace

Trajectory parse_trajectory(std::string_view text, const std::string& name, TrajectoryFormat* format) {
  LineCursor cur(text, name);
  Trajectory traj;
  std::optional<TrajectoryFormat> kind;
  while (cur.next()) {
    std::string_view first;
    if (!is_content(cur.line(), first)) continue;
    std::string_view line = cur.line();
    if (!kind) {
      if (first == "bmesh" || first == "camera") {
        kind = TrajectoryFormat::kBunConf;
      } else {
        std::array<double, 12> v{};
        const std::size_t n = line_numbers(cur, line, v);
        if (n == 8) kind = TrajectoryFormat::kTum;
        else if (n == 12) kind = TrajectoryFormat::kKitti;
        else cur.fail("cannot tell the trajectory format: " + std::to_string(n) +
                      " numbers (TUM has 8, KITTI 12; bun.conf has bmesh lines)");
      }
    }
    if (*kind == TrajectoryFormat::kBunConf) {
      std::string_view kw, file;
      io_detail::next_token(line, kw);
      if (kw == "camera") continue;
      if (kw != "bmesh") cur.fail("expected 'bmesh FILE tx ty tz q0 q1 q2 q3', found " + io_detail::quote(kw));
      if (!io_detail::next_token(line, file)) cur.fail("bmesh line has no file name");
      std::array<double, 7> v{};
      const std::size_t n = line_numbers(cur, line, v);
      if (n != 7) cur.fail("bmesh line needs 7 numbers after the file name, found " + std::to_string(n));
      // Stanford stores the quaternion of the inverse rotation: p_common = R(q)ᵀ·p_scan + t
      // with q = (x, y, z, w) = (q0, q1, q2, q3), verified numerically in ../shared/data/README.md.
      const Eigen::Quaterniond q = unit_quaternion(cur, v[6], v[3], v[4], v[5]);
      Transform T = Transform::Identity();
      T.linear() = rotation_from_quaternion(q).transpose();
      T.translation() = Eigen::Vector3d(v[0], v[1], v[2]);
      traj.stamps.push_back(static_cast<double>(traj.poses.size()));
      traj.poses.push_back(T);
      traj.names.emplace_back(file);
    } else if (*kind == TrajectoryFormat::kTum) {
      std::array<double, 8> v{};
      const std::size_t n = line_numbers(cur, line, v);
      if (n != 8) cur.fail("TUM line needs 8 numbers (stamp tx ty tz qx qy qz qw), found " + std::to_string(n));
      Transform T = Transform::Identity();
      T.linear() = rotation_from_quaternion(unit_quaternion(cur, v[7], v[4], v[5], v[6]));
      T.translation() = Eigen::Vector3d(v[1], v[2], v[3]);
      traj.stamps.push_back(v[0]);
      traj.poses.push_back(T);
    } else {
      std::array<double, 12> v{};
      const std::size_t n = line_numbers(cur, line, v);
      if (n != 12) cur.fail("KITTI line needs 12 numbers (3x4 row-major), found " + std::to_string(n));
      Eigen::Matrix4d M = Eigen::Matrix4d::Identity();
      for (int i = 0; i < 12; ++i) M(i / 4, i % 4) = v[static_cast<std::size_t>(i)];
      try {
        traj.poses.push_back(rigid_from_matrix(M));
      } catch (const InvalidArgument& e) {
        cur.fail(std::string("not a rigid transform: ") + e.what());
      }
      traj.stamps.push_back(static_cast<double>(traj.poses.size() - 1));
    }
  }
  if (traj.poses.empty()) throw ParseError(name, ParseError::Where::kLine, 1, "no poses in file");
  if (format != nullptr) *format = *kind;
  return traj;
}

Trajectory read_trajectory(const std::filesystem::path& path) {
  return parse_trajectory(io_detail::read_file_bytes(path), path.string());
}

namespace {
void check_stamps(const Trajectory& t) {
  if (!t.stamps.empty() && t.stamps.size() != t.poses.size())
    throw InvalidArgument("trajectory has " + std::to_string(t.stamps.size()) + " stamps for " +
                          std::to_string(t.poses.size()) + " poses");
}
}  // namespace

void write_tum(const std::filesystem::path& path, const Trajectory& t) {
  check_stamps(t);
  std::string out = "# timestamp tx ty tz qx qy qz qw (s, m; written by rescuemap)\n";
  for (std::size_t i = 0; i < t.poses.size(); ++i) {
    const Eigen::Quaterniond q = quaternion_from_rotation(t.poses[i].linear());
    const Eigen::Vector3d p = t.poses[i].translation();
    const double vals[8] = {t.stamps.empty() ? static_cast<double>(i) : t.stamps[i], p.x(), p.y(), p.z(),
                            q.x(), q.y(), q.z(), q.w()};
    for (int k = 0; k < 8; ++k) {
      if (k > 0) out += ' ';
      io_detail::append_number(out, vals[k]);
    }
    out += '\n';
  }
  io_detail::write_file_atomic(path, out);
}

void write_kitti(const std::filesystem::path& path, const Trajectory& t) {
  std::string out;
  for (const Transform& T : t.poses) {
    for (int i = 0; i < 12; ++i) {
      if (i > 0) out += ' ';
      io_detail::append_number(out, T.matrix()(i / 4, i % 4));
    }
    out += '\n';
  }
  io_detail::write_file_atomic(path, out);
}

void write_bun_conf(const std::filesystem::path& path, const Trajectory& t) {
  if (t.names.size() != t.poses.size())
    throw InvalidArgument("bun.conf needs one name per pose (" + std::to_string(t.names.size()) + " names for " +
                          std::to_string(t.poses.size()) + " poses)");
  std::string out;
  for (std::size_t i = 0; i < t.poses.size(); ++i) {
    // Inverse of the reader: the file holds the quaternion of R_common_scanᵀ.
    const Eigen::Quaterniond q = quaternion_from_rotation(t.poses[i].linear().transpose());
    const Eigen::Vector3d p = t.poses[i].translation();
    out += "bmesh " + t.names[i];
    const double vals[7] = {p.x(), p.y(), p.z(), q.x(), q.y(), q.z(), q.w()};
    for (double v : vals) {
      out += ' ';
      io_detail::append_number(out, v);
    }
    out += '\n';
  }
  io_detail::write_file_atomic(path, out);
}

}  // namespace rescuemap
