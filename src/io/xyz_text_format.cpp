// uos (.3d/.asc) and XYZ text clouds. 3DTK's uos reader (src/scanio/scan_io_uos.cc)
// reads "x y z" per line and skips a first line that does not parse (the old
// "360 x 225" resolution header); we do the same, and keep a 4th column as
// intensity (the uosr/XYZI convention) when the first point line has one.

#include <string>

#include "detail/formats.hpp"
#include "detail/text.hpp"

namespace rescuemap::io_detail {

namespace {

// Parses up to 4 leading numbers of `line`; returns how many (stops at a non-number).
// `bad` receives the first token that is not a number, if any.
int parse_leading(std::string_view line, float (&v)[4], std::string_view& bad) {
  int n = 0;
  std::string_view tok;
  bad = {};
  while (n < 4 && next_token(line, tok, true)) {
    if (!parse_number(tok, v[n])) {
      bad = tok;
      return n;
    }
    ++n;
  }
  return n;
}

}  // namespace

PointCloud parse_xyz_text(std::span<const char> bytes, const std::string& name) {
  LineCursor cur(std::string_view(bytes.data(), bytes.size()), name);
  PointCloud cloud;
  cloud.reserve(bytes.size() / 24);
  bool first_content = true;
  bool with_intensity = false;
  float v[4];
  std::string_view bad;
  while (cur.next()) {
    std::string_view line = cur.line();
    std::string_view probe = line;
    std::string_view tok;
    if (!next_token(probe, tok, true) || tok.front() == '#') continue;  // blank or comment
    const int n = parse_leading(line, v, bad);
    if (first_content) {
      first_content = false;
      if (n < 3) continue;  // optional header line, e.g. "360 x 225"
      with_intensity = n == 4;
    }
    if (n < 3) {
      if (!bad.empty()) cur.fail("not a number: " + quote(bad) + " (expected x y z)");
      cur.fail("expected 3 numbers x y z, found " + std::to_string(n));
    }
    if (with_intensity && n < 4) {
      if (!bad.empty()) cur.fail("not a number: " + quote(bad) + " (expected intensity)");
      cur.fail("missing 4th column (intensity); the first point line had one");
    }
    if (n == 3 && !bad.empty()) cur.fail("not a number: " + quote(bad));
    cloud.points.emplace_back(v[0], v[1], v[2]);
    if (with_intensity) cloud.intensity.push_back(v[3]);
  }
  if (cloud.empty())
    throw ParseError(name, ParseError::Where::kLine, cur.line_number() == 0 ? 1 : cur.line_number(),
                     cur.line_number() == 0 ? "empty file, no points" : "no points in file");
  return cloud;
}

std::string serialize_xyz_text(const PointCloud& cloud) {
  std::string out;
  out.reserve(cloud.size() * (cloud.has_intensity() ? 40 : 30));
  for (std::size_t i = 0; i < cloud.size(); ++i) {
    const Point3f& p = cloud.points[i];
    append_number(out, p.x());
    out += ' ';
    append_number(out, p.y());
    out += ' ';
    append_number(out, p.z());
    if (cloud.has_intensity()) {
      out += ' ';
      append_number(out, cloud.intensity[i]);
    }
    out += '\n';
  }
  return out;
}

}  // namespace rescuemap::io_detail
