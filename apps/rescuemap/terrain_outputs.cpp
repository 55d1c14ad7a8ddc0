#include "terrain_outputs.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <limits>
#include <string>

#include <fmt/core.h>

#include "rescuemap/core/error.hpp"
#include "rescuemap/io/io_error.hpp"
#include "rescuemap/io/top_view.hpp"

namespace rescuemap::app {

namespace fs = std::filesystem;

// Named, not anonymous: the CLI is a unity build and other files have helpers of these names.
namespace terrain_raster {

constexpr int kMaxSide = 1600;  // px, the larger side of a PNG (a grid larger than this is downsampled)

// 5x7 bitmap glyphs (bit 4 = leftmost column) for the legend's words and the
// scale bar's numbers. top_view.cpp's font has digits only.
struct Glyph {
  char c;
  std::array<std::uint8_t, 7> rows;
};
constexpr std::array<Glyph, 30> kFont = {{
    {'0', {0x0E, 0x11, 0x13, 0x15, 0x19, 0x11, 0x0E}}, {'1', {0x04, 0x0C, 0x04, 0x04, 0x04, 0x04, 0x0E}},
    {'2', {0x0E, 0x11, 0x01, 0x02, 0x04, 0x08, 0x1F}}, {'3', {0x1F, 0x02, 0x04, 0x02, 0x01, 0x11, 0x0E}},
    {'4', {0x02, 0x06, 0x0A, 0x12, 0x1F, 0x02, 0x02}}, {'5', {0x1F, 0x10, 0x1E, 0x01, 0x01, 0x11, 0x0E}},
    {'6', {0x06, 0x08, 0x10, 0x1E, 0x11, 0x11, 0x0E}}, {'7', {0x1F, 0x01, 0x02, 0x04, 0x08, 0x08, 0x08}},
    {'8', {0x0E, 0x11, 0x11, 0x0E, 0x11, 0x11, 0x0E}}, {'9', {0x0E, 0x11, 0x11, 0x0F, 0x01, 0x02, 0x0C}},
    {'.', {0x00, 0x00, 0x00, 0x00, 0x00, 0x0C, 0x0C}}, {'-', {0x00, 0x00, 0x00, 0x1F, 0x00, 0x00, 0x00}},
    {' ', {0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00}}, {'m', {0x00, 0x00, 0x1A, 0x15, 0x15, 0x11, 0x11}},
    {'f', {0x06, 0x09, 0x08, 0x1C, 0x08, 0x08, 0x08}}, {'r', {0x00, 0x00, 0x16, 0x19, 0x10, 0x10, 0x10}},
    {'e', {0x00, 0x00, 0x0E, 0x11, 0x1F, 0x10, 0x0E}}, {'i', {0x04, 0x00, 0x0C, 0x04, 0x04, 0x04, 0x0E}},
    {'s', {0x00, 0x00, 0x0F, 0x10, 0x0E, 0x01, 0x1E}}, {'k', {0x10, 0x10, 0x12, 0x14, 0x18, 0x14, 0x12}},
    {'y', {0x00, 0x00, 0x11, 0x11, 0x0F, 0x01, 0x0E}}, {'b', {0x10, 0x10, 0x16, 0x19, 0x11, 0x11, 0x1E}},
    {'l', {0x0C, 0x04, 0x04, 0x04, 0x04, 0x04, 0x0E}}, {'o', {0x00, 0x00, 0x0E, 0x11, 0x11, 0x11, 0x0E}},
    {'c', {0x00, 0x00, 0x0E, 0x10, 0x10, 0x11, 0x0E}}, {'d', {0x01, 0x01, 0x0D, 0x13, 0x11, 0x11, 0x0F}},
    {'u', {0x00, 0x00, 0x11, 0x11, 0x11, 0x13, 0x0D}}, {'n', {0x00, 0x00, 0x16, 0x19, 0x11, 0x11, 0x11}},
    {'w', {0x00, 0x00, 0x11, 0x11, 0x15, 0x15, 0x0A}}, {'t', {0x08, 0x08, 0x1C, 0x08, 0x08, 0x09, 0x06}},
}};

int text_width(const std::string& s, int scale) { return static_cast<int>(s.size()) * 6 * scale - scale; }

void draw_text(RgbImage& img, int x, int y, const std::string& s, int scale, Rgb c) {
  for (char ch : s) {
    const auto it = std::find_if(kFont.begin(), kFont.end(), [ch](const Glyph& g) { return g.c == ch; });
    if (it != kFont.end())
      for (int row = 0; row < 7; ++row)
        for (int col = 0; col < 5; ++col)
          if (it->rows[static_cast<std::size_t>(row)] & (0x10 >> col))
            for (int dy = 0; dy < scale; ++dy)
              for (int dx = 0; dx < scale; ++dx) img.set(x + col * scale + dx, y + row * scale + dy, c);
    x += 6 * scale;
  }
}

void fill_rect(RgbImage& img, int x0, int y0, int x1, int y1, Rgb c) {  // inclusive corners
  for (int y = std::max(y0, 0); y <= std::min(y1, img.height - 1); ++y)
    for (int x = std::max(x0, 0); x <= std::min(x1, img.width - 1); ++x) img.set(x, y, c);
}

std::string format_metres(double v) {
  if (v >= 1.0 && v == std::round(v)) return fmt::format("{:.0f} m", v);
  return fmt::format("{:.2g} m", v);
}

// Pixels per cell (>= 1) or cells per pixel (>= 1) for a grid of n cells on its larger side.
struct Scale {
  int px_per_cell = 1;
  int cells_per_px = 1;
};
Scale pick_scale(int n) {
  Scale s;
  if (n <= kMaxSide)
    s.px_per_cell = std::clamp(kMaxSide / std::max(n, 1), 1, 8);
  else
    s.cells_per_px = (n + kMaxSide - 1) / kMaxSide;
  return s;
}

// Which class a pixel over several cells shows: the most restrictive known one.
int priority(TerrainClass c) {
  switch (c) {
    case TerrainClass::kBlocked: return 3;
    case TerrainClass::kRisky: return 2;
    case TerrainClass::kFree: return 1;
    default: return 0;
  }
}

void write_text(const fs::path& path, const std::string& text, bool binary = false) {
  fs::path tmp = path;
  tmp += ".tmp";
  {
    std::ofstream out(tmp, binary ? std::ios::binary | std::ios::trunc : std::ios::trunc);
    if (!out) throw IoError("cannot write " + path.string());
    out << text;
    out.flush();
    if (!out) throw IoError("cannot write " + path.string());
  }
  std::error_code ec;
  fs::rename(tmp, path, ec);
  if (ec) throw IoError("cannot rename onto " + path.string());
}

}  // namespace terrain_raster

Rgb terrain_class_colour(TerrainClass c) {
  switch (c) {
    case TerrainClass::kFree: return {60, 170, 75};
    case TerrainClass::kRisky: return {245, 160, 30};
    case TerrainClass::kBlocked: return {200, 30, 40};
    default: return {215, 215, 215};
  }
}

void write_elevation_png(const fs::path& path, const ElevationGrid& g, const std::vector<Eigen::Vector3d>& origins) {
  using namespace terrain_raster;
  // Reuses the map top view: one point per known cell at its centre and height,
  // drawn as a square of the cell's size in pixels.
  std::vector<Point3f> pts;
  for (int j = 0; j < g.ny; ++j)
    for (int i = 0; i < g.nx; ++i) {
      const std::size_t k = g.index(i, j);
      if (!g.known(k)) continue;
      const Eigen::Vector2d c = g.center(i, j);
      pts.emplace_back(static_cast<float>(c.x()), static_cast<float>(c.y()), g.height[k]);
    }
  std::vector<Transform> poses;
  for (const Eigen::Vector3d& o : origins) {
    Transform T = Transform::Identity();
    T.translation() = o;
    poses.push_back(T);
  }
  if (pts.empty() && poses.empty()) {  // nothing known: an empty picture, not an error
    write_png(path, RgbImage(64, 64, Rgb{215, 215, 215}));
    return;
  }
  const Scale s = pick_scale(std::max(g.nx, g.ny));
  TopViewOptions o;
  o.resolution = g.cell_size * s.cells_per_px / s.px_per_cell;
  o.point_size = s.px_per_cell + (s.px_per_cell > 1 ? 1 : 0);  // one pixel of overlap: no seams from rounding
  o.draw_trajectory = !poses.empty();
  write_top_view_png(path, pts, poses, o);
}

void write_traversability_png(const fs::path& path, const TraversabilityGrid& g,
                              const std::vector<Eigen::Vector3d>& origins) {
  using namespace terrain_raster;
  const Scale s = pick_scale(std::max(g.nx, g.ny));
  const int margin = 24;
  const int w_cells = (g.nx + s.cells_per_px - 1) / s.cells_per_px, h_cells = (g.ny + s.cells_per_px - 1) / s.cells_per_px;
  const int w = std::max(w_cells * s.px_per_cell + 2 * margin, 200), h = std::max(h_cells * s.px_per_cell + 2 * margin, 160);
  RgbImage img(w, h, Rgb{255, 255, 255});
  for (int pj = 0; pj < h_cells; ++pj)
    for (int pi = 0; pi < w_cells; ++pi) {
      TerrainClass best = TerrainClass::kUnknown;
      for (int j = pj * s.cells_per_px; j < std::min(g.ny, (pj + 1) * s.cells_per_px); ++j)
        for (int i = pi * s.cells_per_px; i < std::min(g.nx, (pi + 1) * s.cells_per_px); ++i)
          if (priority(g.cls[g.index(i, j)]) > priority(best)) best = g.cls[g.index(i, j)];
      const int x0 = margin + pi * s.px_per_cell, y0 = margin + (h_cells - 1 - pj) * s.px_per_cell;
      fill_rect(img, x0, y0, x0 + s.px_per_cell - 1, y0 + s.px_per_cell - 1, terrain_class_colour(best));
    }
  // Scan origins: small black dots (x right, y up).
  const double m_per_px = g.cell_size * s.cells_per_px / s.px_per_cell;
  const int dot = std::max(1, s.px_per_cell / 2);
  for (const Eigen::Vector3d& o : origins) {
    const int u = margin + static_cast<int>(std::floor((o.x() - g.x0) / m_per_px));
    const int v = margin + h_cells * s.px_per_cell - 1 - static_cast<int>(std::floor((o.y() - g.y0) / m_per_px));
    fill_rect(img, u - dot, v - dot, u + dot, v + dot, Rgb{0, 0, 0});
  }
  const int scale = std::max(w, h) >= 1000 ? 2 : 1;
  const int pad = 4 * scale;
  const Rgb white{255, 255, 255}, black{0, 0, 0};
  // Class legend, top right.
  const TerrainClass classes[] = {TerrainClass::kFree, TerrainClass::kRisky, TerrainClass::kBlocked, TerrainClass::kUnknown};
  const int row_h = 9 * scale, sw = 7 * scale;
  const int lw = sw + text_width("unknown", scale) + 3 * pad, lh = 4 * row_h + 2 * pad;
  const int lx = w - 2 - lw, ly = 2;
  fill_rect(img, lx, ly, lx + lw, ly + lh, white);
  for (int r = 0; r < 4; ++r) {
    const int y = ly + pad + r * row_h;
    fill_rect(img, lx + pad, y, lx + pad + sw - 1, y + sw - 1, terrain_class_colour(classes[r]));
    draw_text(img, lx + 2 * pad + sw, y, terrain_class_name(classes[r]), scale, black);
  }
  // Scale bar, bottom left: the "nice" length 1, 2 or 5 × 10^k near a fifth of the width.
  const double target = 0.2 * (w - 2 * margin) * m_per_px;
  const double p10 = std::pow(10.0, std::floor(std::log10(target)));
  double bar_m = p10;
  for (double mult : {5.0, 2.0, 1.0})
    if (mult * p10 <= target) {
      bar_m = mult * p10;
      break;
    }
  const int bar_px = std::max(1, static_cast<int>(std::lround(bar_m / m_per_px)));
  const std::string label = format_metres(bar_m);
  const int box_w = std::max(bar_px, text_width(label, scale)) + 2 * pad, box_h = 7 * scale + 3 * pad + 3 * scale;
  const int bx = 2, by = h - 2 - box_h;
  fill_rect(img, bx, by, bx + box_w, by + box_h, white);
  draw_text(img, bx + pad, by + pad, label, scale, black);
  const int bar_y = by + 2 * pad + 7 * scale;
  fill_rect(img, bx + pad, bar_y, bx + pad + bar_px - 1, bar_y + 3 * scale - 1, black);
  write_png(path, img);
}

void write_map_server(const fs::path& pgm, const fs::path& yaml, const TraversabilityGrid& g) {
  using namespace terrain_raster;
  // Binary PGM (P5), top row = north, as map_server reads it with the origin at
  // the lower-left pixel.
  std::string data = fmt::format("P5\n# rescuemap terrain: traversability (blocked 0, unknown 205, free 254)\n{} {}\n255\n", g.nx, g.ny);
  const std::size_t head = data.size();
  data.resize(head + g.size());
  for (int j = 0; j < g.ny; ++j)
    for (int i = 0; i < g.nx; ++i) {
      const std::size_t k = g.index(i, j);
      std::uint8_t v = 205;
      if (g.cls[k] == TerrainClass::kBlocked) v = 0;
      else if (g.cls[k] == TerrainClass::kFree || g.cls[k] == TerrainClass::kRisky)
        v = static_cast<std::uint8_t>(254 - std::lround(48.0 * std::clamp(static_cast<double>(g.cost[k]), 0.0, 1.0)));
      data[head + static_cast<std::size_t>(g.ny - 1 - j) * static_cast<std::size_t>(g.nx) + static_cast<std::size_t>(i)] =
          static_cast<char>(v);
    }
  write_text(pgm, data, true);
  write_text(yaml, fmt::format("image: {}\nmode: trinary\nresolution: {}\norigin: [{}, {}, 0.0]\nnegate: 0\n"
                               "occupied_thresh: 0.65\nfree_thresh: 0.196\n",
                               pgm.filename().string(), g.cell_size, g.x0, g.y0));
}

void write_raw_grid(const fs::path& raw, const fs::path& hdr, const ElevationGrid& e, const TraversabilityGrid& t) {
  using namespace terrain_raster;
  if (e.size() != t.size()) throw InvalidArgument("terrain: elevation and traversability grids differ in size");
  const std::size_t n = e.size();
  std::vector<float> bands(11 * n);
  for (int j = 0; j < e.ny; ++j)
    for (int i = 0; i < e.nx; ++i) {
      const std::size_t k = e.index(i, j);
      const std::size_t r = static_cast<std::size_t>(e.ny - 1 - j) * static_cast<std::size_t>(e.nx) + static_cast<std::size_t>(i);
      const float vals[11] = {e.height[k],  e.min[k],       e.max[k],    e.mean[k],      e.variance[k],
                              static_cast<float>(e.count[k]), t.slope_deg[k], t.step[k], t.roughness[k], t.cost[k],
                              static_cast<float>(static_cast<int>(t.cls[k]))};
      for (std::size_t b = 0; b < 11; ++b) bands[b * n + r] = vals[b];
    }
  static_assert(std::numeric_limits<float>::is_iec559);
  std::string bytes(bands.size() * sizeof(float), '\0');
  std::memcpy(bytes.data(), bands.data(), bytes.size());  // little-endian hosts only (x86-64, arm64)
  write_text(raw, bytes, true);
  write_text(hdr, fmt::format(
      "ENVI\ndescription = {{rescuemap terrain grid: map frame, metres, z up; NaN = unknown; "
      "class 0 unknown 1 free 2 risky 3 blocked}}\nsamples = {}\nlines = {}\nbands = 11\nheader offset = 0\n"
      "file type = ENVI Standard\ndata type = 4\ninterleave = bsq\nbyte order = 0\n"
      "map info = {{Arbitrary, 1, 1, {}, {}, {}, {}, 0, North}}\n"
      "band names = {{height, min, max, mean, variance, count, slope_deg, step, roughness, cost, class}}\n"
      "data ignore value = nan\n",
      e.nx, e.ny, e.x0, e.y0 + e.ny * e.cell_size, e.cell_size, e.cell_size));
}

nlohmann::json terrain_statistics(const ElevationGrid& e, const TraversabilityGrid& t) {
  const ClassCounts c = count_classes(t);
  double z_lo = std::numeric_limits<double>::infinity(), z_hi = -z_lo;
  std::size_t overhang = 0, points = 0;
  for (std::size_t k = 0; k < e.size(); ++k) {
    if (!e.known(k)) continue;
    z_lo = std::min(z_lo, static_cast<double>(e.height[k]));
    z_hi = std::max(z_hi, static_cast<double>(e.height[k]));
    if (e.levels[k] > 1) ++overhang;
    points += e.count[k];
  }
  const double area = e.cell_size * e.cell_size;
  nlohmann::json j;
  j["grid"] = {{"cell_size_m", e.cell_size}, {"x0_m", e.x0}, {"y0_m", e.y0}, {"nx", e.nx}, {"ny", e.ny}};
  j["elevation"] = {{"known_cells", e.known_cells()},
                    {"ground_points", points},
                    {"cells_with_overhang", overhang},
                    {"height_min_m", e.known_cells() ? z_lo : 0.0},
                    {"height_max_m", e.known_cells() ? z_hi : 0.0}};
  auto cls = [&](std::size_t n) {
    return nlohmann::json{{"cells", n}, {"area_m2", static_cast<double>(n) * area},
                          {"share_of_known", c.known() ? static_cast<double>(n) / static_cast<double>(c.known()) : 0.0}};
  };
  j["classes"] = {{"free", cls(c.free)}, {"risky", cls(c.risky)}, {"blocked", cls(c.blocked)},
                  {"unknown", {{"cells", c.unknown}, {"area_m2", static_cast<double>(c.unknown) * area}}}};
  return j;
}

}  // namespace rescuemap::app
