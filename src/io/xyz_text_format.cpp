// uos (.3d/.asc) and XYZ text clouds. 3DTK's uos reader (src/scanio/scan_io_uos.cc)
// reads "x y z" per line and skips a first line that does not parse (the old
// "360 x 225" resolution header); we do the same, and keep a 4th column as
// reflectance (3DTK's uosr) in .3d/.asc. For .xyz/.txt the columns are named by
// ReadOptions::columns, else by a header line (CloudCompare writes
// "//X,Y,Z,R,G,B,Nx,Ny,Nz"), else guessed from the count with a warning
// (Open3D's x y z nx ny nz, CloudCompare's x y z r g b): docs/io.md.

#include <algorithm>
#include <charconv>
#include <cmath>
#include <optional>
#include <string>
#include <vector>

#include "detail/formats.hpp"
#include "detail/text.hpp"

namespace rescuemap::io_detail {

namespace {

enum class Col { kX, kY, kZ, kNx, kNy, kNz, kIntensity, kSkip };

std::optional<Col> column_of(std::string n) {
  n = lower(n);
  if (n == "x") return Col::kX;
  if (n == "y") return Col::kY;
  if (n == "z") return Col::kZ;
  if (n == "nx" || n == "normal_x") return Col::kNx;
  if (n == "ny" || n == "normal_y") return Col::kNy;
  if (n == "nz" || n == "normal_z") return Col::kNz;
  if (n == "i" || n == "intensity" || n == "reflectance" || n == "scalar_intensity") return Col::kIntensity;
  if (n == "r" || n == "g" || n == "b" || n == "a" || n == "red" || n == "green" || n == "blue" || n == "alpha" ||
      n == "_" || n == "skip" || n == "time" || n == "t" || n == "ring" || n.rfind("scalar_", 0) == 0)
    return Col::kSkip;
  return std::nullopt;
}

// Validated layout: which column feeds what (-1 = absent).
struct Columns {
  int xyz[3] = {-1, -1, -1};
  int normal[3] = {-1, -1, -1};
  int intensity = -1;
  int needed = 3;  // a data line must have at least this many values
};

// From names; nullopt (with `why`) if they are not a usable layout.
std::optional<Columns> columns_from_names(const std::vector<std::string>& names, std::string& why) {
  Columns c;
  for (std::size_t i = 0; i < names.size(); ++i) {
    const auto col = column_of(names[i]);
    if (!col) {
      why = "unknown column name " + quote(names[i]) + " (known: x y z nx ny nz intensity r g b _)";
      return std::nullopt;
    }
    int* slot = nullptr;
    switch (*col) {
      case Col::kX: slot = &c.xyz[0]; break;
      case Col::kY: slot = &c.xyz[1]; break;
      case Col::kZ: slot = &c.xyz[2]; break;
      case Col::kNx: slot = &c.normal[0]; break;
      case Col::kNy: slot = &c.normal[1]; break;
      case Col::kNz: slot = &c.normal[2]; break;
      case Col::kIntensity: slot = &c.intensity; break;
      case Col::kSkip: break;
    }
    if (slot == nullptr) continue;
    if (*slot >= 0) {
      why = "column " + quote(names[i]) + " named twice";
      return std::nullopt;
    }
    *slot = static_cast<int>(i);
    c.needed = std::max(c.needed, static_cast<int>(i) + 1);
  }
  if (c.xyz[0] < 0 || c.xyz[1] < 0 || c.xyz[2] < 0) {
    why = "columns must name x, y and z";
    return std::nullopt;
  }
  const int nn = (c.normal[0] >= 0) + (c.normal[1] >= 0) + (c.normal[2] >= 0);
  if (nn != 0 && nn != 3) {
    why = "columns name some of nx ny nz but not all three";
    return std::nullopt;
  }
  return c;
}

// A header line naming the columns: "x y z nx ny nz", "//X,Y,Z,R,G,B" (CloudCompare), "# x y z i".
std::optional<std::vector<std::string>> header_names(std::string_view line) {
  while (!line.empty() && (is_space(line.front()) || line.front() == '#' || line.front() == '/')) line.remove_prefix(1);
  std::vector<std::string> names;
  std::string_view tok;
  while (next_token(line, tok, true)) {
    if (!column_of(std::string(tok))) return std::nullopt;
    names.emplace_back(tok);
  }
  if (names.size() < 3) return std::nullopt;
  std::string why;
  if (!columns_from_names(names, why)) return std::nullopt;
  return names;
}

enum class Tok { kNumber, kOutOfRange, kWord };

// Whole-token double; kOutOfRange for a number a double cannot hold (1e400).
Tok classify(std::string_view tok, double& v) {
  if (!tok.empty() && tok.front() == '+') tok.remove_prefix(1);
  if (tok.empty()) return Tok::kWord;
  const char* end = tok.data() + tok.size();
  auto [ptr, ec] = std::from_chars(tok.data(), end, v);
  if (ptr != end) return Tok::kWord;
  if (ec == std::errc::result_out_of_range) return Tok::kOutOfRange;
  return ec == std::errc() ? Tok::kNumber : Tok::kWord;
}

constexpr int kMaxColumns = 64;

}  // namespace

void parse_xyz_text(std::span<const char> bytes, const std::string& name, bool uos, const ReadOptions& options,
                    ParseResult& out) {
  LineCursor cur(std::string_view(bytes.data(), bytes.size()), name);
  std::optional<Columns> cols;
  std::string why;
  if (!options.columns.empty()) {
    if (uos) throw InvalidArgument(name + ": --columns applies to .xyz/.txt only; .3d/.asc are x y z [reflectance]");
    cols = columns_from_names(options.columns, why);
    if (!cols) throw InvalidArgument("--columns: " + why);
  }
  // Rows as text is read: up to kMaxColumns doubles each, the count, the line; the layout may
  // be decided only after looking at the values (6 columns: normals or colours?).
  std::vector<double> vals;
  std::vector<float> fvals;  // the same values parsed as float directly (no double rounding)
  std::vector<int> counts;
  std::vector<std::pair<std::size_t, std::string>> words;  // (row, token): a word after the numbers
  std::vector<std::size_t> lines;
  std::vector<char> keep_text;  // per value: the text holds digits a float cannot keep
  vals.reserve(bytes.size() / 8);
  bool first_content = true;
  int width = 0;  // values per row stored (the first data line's count, capped)
  std::optional<std::vector<std::string>> named;
  while (cur.next()) {
    std::string_view line = cur.line();
    std::string_view probe = line;
    std::string_view tok;
    if (!next_token(probe, tok, true)) continue;  // blank
    const bool comment = tok.front() == '#' || (tok.size() >= 2 && tok[0] == '/' && tok[1] == '/');
    if (comment) {
      if (first_content && !named && !uos) named = header_names(line);
      continue;
    }
    // Classify the leading tokens.
    double row[kMaxColumns];
    float frow[kMaxColumns];
    char exact_row[kMaxColumns];
    int n = 0;
    std::string_view rest = line;
    std::string_view bad;
    Tok bad_kind = Tok::kNumber;
    while (next_token(rest, tok, true)) {
      double d = 0;
      const Tok k = classify(tok, d);
      if (k != Tok::kNumber) {
        bad = tok;
        bad_kind = k;
        break;
      }
      float f = 0;
      const auto [fp, fec] = std::from_chars(tok.data() + (tok.front() == '+'), tok.data() + tok.size(), f);
      (void)fp;
      if (fec == std::errc::result_out_of_range && std::isfinite(d)) {
        bad = tok;
        bad_kind = Tok::kOutOfRange;
        break;
      }
      if (n < kMaxColumns) {
        row[n] = d;
        frow[n] = f;
        // More digits than a float keeps (a token of <= 7 characters always fits one).
        bool exact = false;
        if (tok.size() > 7 && std::isfinite(d)) {
          char buf[32];
          const auto [pe, ece] = std::to_chars(buf, buf + sizeof(buf), f);
          double back = 0;
          std::from_chars(buf, pe, back);
          exact = ece == std::errc() && back != d;
        }
        exact_row[n] = exact ? 1 : 0;
      }
      ++n;
    }
    if (first_content) {
      first_content = false;
      // The optional header line ("360 x 225" in 3DTK, or one naming the columns) has fewer than
      // three numeric-looking leading tokens; "1e39 2 3" has three and is a point with a bad value.
      int numeric_looking = 0;
      std::string_view all = line;
      double ignored = 0;
      while (next_token(all, tok, true) && classify(tok, ignored) != Tok::kWord) ++numeric_looking;
      if (numeric_looking < 3) {
        if (!uos && !named) named = header_names(line);
        continue;
      }
    }
    if (width == 0) width = std::max(3, std::min(n, kMaxColumns));  // the first point line decides
    if (bad_kind == Tok::kOutOfRange)
      cur.fail("not a number: " + quote(bad) + " is outside the range of a float (magnitude 1.4e-45 to 3.4e38)");
    if (n < 3) {
      if (!bad.empty()) cur.fail("not a number: " + quote(bad) + " (expected x y z)");
      cur.fail("expected 3 numbers x y z, found " + std::to_string(n));
    }
    if (!bad.empty()) words.emplace_back(counts.size(), quote(bad));
    for (int c = 0; c < width; ++c) {
      vals.push_back(c < n ? row[c] : 0.0);
      fvals.push_back(c < n ? frow[c] : 0.0f);
      keep_text.push_back(c < n ? exact_row[c] : 0);
    }
    counts.push_back(bad.empty() ? n : -n - 1);  // negative: a word followed the numbers
    lines.push_back(cur.line_number());
  }
  const std::size_t rows = counts.size();
  if (rows == 0)
    throw ParseError(name, ParseError::Where::kLine, cur.line_number() == 0 ? 1 : cur.line_number(),
                     cur.line_number() == 0 ? "empty file, no points" : "no points in file");
  if (!cols && named) {
    cols = columns_from_names(*named, why);
  }
  if (!cols) {
    Columns c;
    c.xyz[0] = 0, c.xyz[1] = 1, c.xyz[2] = 2;
    if (uos) {
      if (width >= 4) c.intensity = 3, c.needed = 4;
    } else if (width == 4) {
      c.intensity = 3, c.needed = 4;  // XYZI, the common 4-column text cloud
    } else if (width >= 6) {
      // Open3D's x y z nx ny nz or CloudCompare's x y z r g b: look at columns 4-6.
      bool rgb = true, unit = true;
      for (std::size_t r = 0; r < rows && (rgb || unit); ++r) {
        const double* v = &vals[r * static_cast<std::size_t>(width)];
        for (int a = 3; a < 6; ++a) rgb = rgb && v[a] >= 0.0 && v[a] <= 255.0 && v[a] == std::floor(v[a]);
        unit = unit && std::abs(std::hypot(v[3], v[4], v[5]) - 1.0) < 1e-2;
      }
      if (unit && !rgb) {
        c.normal[0] = 3, c.normal[1] = 4, c.normal[2] = 5, c.needed = 6;
        out.warnings.push_back(name + ": " + std::to_string(width) +
                               " columns and no header: columns 4-6 are unit vectors, read as nx ny nz"
                               " (say --columns to choose)");
      } else if (rgb && !unit) {
        out.warnings.push_back(name + ": " + std::to_string(width) +
                               " columns and no header: columns 4-6 are integers 0..255, read as r g b and not"
                               " kept (say --columns to choose)");
      } else {
        out.warnings.push_back(name + ": " + std::to_string(width) +
                               " columns and no header: cannot tell normals from colours, only x y z read"
                               " (say --columns x,y,z,nx,ny,nz or x,y,z,r,g,b)");
      }
    } else if (width == 5) {
      c.intensity = 3, c.needed = 4;
      out.warnings.push_back(name + ": 5 columns and no header: 4th read as intensity, 5th ignored"
                                    " (say --columns to choose)");
    }
    cols = c;
  }
  if (cols->needed > width && rows > 0) {
    // The first data line decides the stored width; a layout needing more is an error there.
    throw ParseError(name, ParseError::Where::kLine, lines[0],
                     "expected " + std::to_string(cols->needed) + " columns (" +
                         (options.columns.empty() ? std::string("from the header") : std::string("--columns")) +
                         "), found " + std::to_string(width));
  }
  const bool with_normals = cols->normal[0] >= 0;
  const bool with_intensity = cols->intensity >= 0;
  bool keep64 = false;
  std::size_t next_word = 0;
  for (std::size_t r = 0; r < rows; ++r) {
    const int n = counts[r] < 0 ? -counts[r] - 1 : counts[r];
    if (counts[r] < 0) {
      const std::string& w = words[next_word++].second;
      throw ParseError(name, ParseError::Where::kLine, lines[r],
                       "not a number: " + w + " in column " + std::to_string(n + 1) +
                           (n < cols->needed ? " (expected " + std::to_string(cols->needed) + " numbers)"
                                             : std::string()));
    }
    if (n < cols->needed) {
      throw ParseError(name, ParseError::Where::kLine, lines[r],
                       with_intensity && n == 3 && cols->needed == 4
                           ? std::string("missing 4th column (intensity); the first point line had one")
                           : "expected " + std::to_string(cols->needed) + " numbers, found " + std::to_string(n));
    }
    for (int a = 0; a < 3; ++a) keep64 = keep64 || keep_text[r * static_cast<std::size_t>(width) + cols->xyz[a]];
  }
  out.keep64 = keep64;
  PointCloud& cloud = out.cloud;
  cloud.reserve(rows);
  if (keep64) out.xyz64.reserve(rows);
  if (with_normals) cloud.normals.reserve(rows);
  if (with_intensity) cloud.intensity.reserve(rows);
  for (std::size_t r = 0; r < rows; ++r) {
    const std::size_t at = r * static_cast<std::size_t>(width);
    const double* v = &vals[at];
    const float* f = &fvals[at];
    if (keep64) out.xyz64.emplace_back(v[cols->xyz[0]], v[cols->xyz[1]], v[cols->xyz[2]]);
    cloud.points.emplace_back(f[cols->xyz[0]], f[cols->xyz[1]], f[cols->xyz[2]]);
    if (with_normals) cloud.normals.emplace_back(f[cols->normal[0]], f[cols->normal[1]], f[cols->normal[2]]);
    if (with_intensity) cloud.intensity.push_back(f[cols->intensity]);
  }
}

std::string serialize_xyz_text(const PointCloud& cloud, const std::vector<Eigen::Vector3d>* xyz64) {
  std::string out;
  out.reserve(cloud.size() * (cloud.has_intensity() ? 40 : 30));
  for (std::size_t i = 0; i < cloud.size(); ++i) {
    if (xyz64 != nullptr) {
      const Eigen::Vector3d& p = (*xyz64)[i];
      append_number(out, p.x());
      out += ' ';
      append_number(out, p.y());
      out += ' ';
      append_number(out, p.z());
    } else {
      const Point3f& p = cloud.points[i];
      append_number(out, p.x());
      out += ' ';
      append_number(out, p.y());
      out += ' ';
      append_number(out, p.z());
    }
    if (cloud.has_intensity()) {
      out += ' ';
      append_number(out, cloud.intensity[i]);
    }
    out += '\n';
  }
  return out;
}

}  // namespace rescuemap::io_detail
