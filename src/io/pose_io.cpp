// 3DTK .pose / .frames and plain-text poses. Conventions from 3DTK's
// src/slam6d/basicScan.cc (readFrames/.pose) and include/slam6d/globals.icc
// (EulerToMatrix4: R = Rx·Ry·Rz, angles in degrees in the file; .frames matrices
// are column-major OpenGL order with the translation in elements 12..14).

#include "rescuemap/io/pose_io.hpp"

#include <array>
#include <cmath>
#include <numbers>
#include <string>

#include "detail/text.hpp"
#include "rescuemap/core/error.hpp"
#include "rescuemap/core/frame_3dtk.hpp"
#include "rescuemap/core/rotation.hpp"

namespace rescuemap {

namespace {

// All numbers of a text, '#' comments skipped; fails on the first non-number.
std::vector<double> numbers_of(io_detail::LineCursor& cur, std::size_t* last_line) {
  std::vector<double> v;
  while (cur.next()) {
    std::string_view line = cur.line();
    const auto hash = line.find('#');
    if (hash != std::string_view::npos) line = line.substr(0, hash);
    std::string_view tok;
    bool any = false;
    while (io_detail::next_token(line, tok)) {
      double x = 0;
      if (!io_detail::parse_number(tok, x)) cur.fail("not a number: " + io_detail::quote(tok));
      v.push_back(x);
      any = true;
    }
    if (any) *last_line = cur.line_number();
  }
  return v;
}

Transform rigid_or_fail(const Eigen::Matrix4d& M, const std::string& name, std::size_t line) {
  try {
    return rigid_from_matrix(M);
  } catch (const InvalidArgument& e) {
    throw ParseError(name, ParseError::Where::kLine, line, std::string("not a rigid transform: ") + e.what());
  }
}

std::string pose_path_string(const std::filesystem::path& p) { return p.string(); }

}  // namespace

Transform parse_pose_3dtk(std::string_view text, const std::string& name) {
  io_detail::LineCursor cur(text, name);
  std::size_t last = 1;
  const std::vector<double> v = numbers_of(cur, &last);
  if (v.size() != 6)
    throw ParseError(name, ParseError::Where::kLine, last,
                     "a .pose file needs 6 numbers (x y z in cm, then θx θy θz in degrees), found " +
                         std::to_string(v.size()));
  for (double x : v)
    if (!std::isfinite(x)) throw ParseError(name, ParseError::Where::kLine, last, "non-finite number in pose");
  return frame3dtk::pose_from_euler_deg(Eigen::Vector3d(v[0], v[1], v[2]), Eigen::Vector3d(v[3], v[4], v[5]));
}

std::vector<FramesEntry> parse_frames(std::string_view text, const std::string& name) {
  io_detail::LineCursor cur(text, name);
  std::vector<FramesEntry> out;
  while (cur.next()) {
    std::string_view line = cur.line();
    std::string_view tok;
    std::array<double, 17> v{};
    std::size_t n = 0;
    while (io_detail::next_token(line, tok)) {
      if (n == 17) cur.fail("more than 17 numbers on a .frames line");
      if (!io_detail::parse_number(tok, v[n])) cur.fail("not a number: " + io_detail::quote(tok));
      ++n;
    }
    if (n == 0) continue;
    if (n != 17) cur.fail("a .frames line needs 17 numbers (16 column-major matrix + type), found " + std::to_string(n));
    const Eigen::Matrix4d M = Eigen::Map<const Eigen::Matrix4d>(v.data());  // column-major, as 3DTK writes
    if (!M.allFinite()) cur.fail("non-finite number in matrix");
    const double type = v[16];
    if (type != std::floor(type) || type < 0 || type > 1000) cur.fail("type flag must be a small integer");
    const Transform T3 = rigid_or_fail(M, name, cur.line_number());
    out.push_back(FramesEntry{frame3dtk::pose_to_ours(T3.matrix()), static_cast<int>(type)});
  }
  if (out.empty()) throw ParseError(name, ParseError::Where::kLine, 1, "no frames in file");
  return out;
}

Transform parse_pose_text(std::string_view text, const std::string& name) {
  io_detail::LineCursor cur(text, name);
  std::size_t last = 1;
  const std::vector<double> v = numbers_of(cur, &last);
  for (double x : v)
    if (!std::isfinite(x)) throw ParseError(name, ParseError::Where::kLine, last, "non-finite number in pose");
  if (v.size() == 16 || v.size() == 12) {
    Eigen::Matrix4d M = Eigen::Matrix4d::Identity();
    for (std::size_t i = 0; i < v.size(); ++i) M(static_cast<int>(i / 4), static_cast<int>(i % 4)) = v[i];
    return rigid_or_fail(M, name, last);
  }
  if (v.size() == 6) {
    Transform T = Transform::Identity();
    T.linear() = rotation_from_rpy(v[3], v[4], v[5]);
    T.translation() = Eigen::Vector3d(v[0], v[1], v[2]);
    return T;
  }
  throw ParseError(name, ParseError::Where::kLine, last,
                   "a pose needs 16 numbers (4x4 row-major), 12 (3x4 [R|t]) or 6 (x y z roll pitch yaw; m, rad), "
                   "found " + std::to_string(v.size()));
}

Transform read_pose(const std::filesystem::path& path) {
  const std::string text = io_detail::read_file_bytes(path);
  const std::string ext = io_detail::lower(path.extension().string());
  if (ext == ".pose") return parse_pose_3dtk(text, pose_path_string(path));
  if (ext == ".frames") return parse_frames(text, pose_path_string(path)).back().T_ours;
  return parse_pose_text(text, pose_path_string(path));
}

std::vector<FramesEntry> read_frames(const std::filesystem::path& path) {
  return parse_frames(io_detail::read_file_bytes(path), path.string());
}

void write_pose_3dtk(const std::filesystem::path& path, const Transform& T_ours) {
  Eigen::Vector3d t_cm, e_deg;
  frame3dtk::pose_to_euler_deg(T_ours, t_cm, e_deg);
  std::string out;
  for (int line = 0; line < 2; ++line) {
    const Eigen::Vector3d& v = line == 0 ? t_cm : e_deg;
    for (int a = 0; a < 3; ++a) {
      if (a > 0) out += ' ';
      io_detail::append_number(out, v[a]);
    }
    out += '\n';
  }
  io_detail::write_file_atomic(path, out);
}

void write_frames(const std::filesystem::path& path, const std::vector<FramesEntry>& frames) {
  std::string out;
  for (const FramesEntry& f : frames) {
    const Eigen::Matrix4d M = frame3dtk::pose_to_3dtk(f.T_ours);
    for (int i = 0; i < 16; ++i) {
      io_detail::append_number(out, M(i % 4, i / 4));  // column-major
      out += ' ';
    }
    out += std::to_string(f.type);
    out += '\n';
  }
  io_detail::write_file_atomic(path, out);
}

}  // namespace rescuemap
