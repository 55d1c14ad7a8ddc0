#include "rescuemap/io/top_view.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <string>

#include "rescuemap/core/error.hpp"

namespace rescuemap {

namespace {

constexpr int kMaxImageSide = 16384;

std::uint8_t to_byte(double v) { return static_cast<std::uint8_t>(std::lround(std::clamp(v, 0.0, 1.0) * 255.0)); }

// 5x7 bitmap glyphs, one 5-bit row per entry (bit 4 = leftmost column), for the
// characters the labels need.
struct Glyph {
  char c;
  std::array<std::uint8_t, 7> rows;
};
constexpr std::array<Glyph, 14> kFont = {{
    {'0', {0x0E, 0x11, 0x13, 0x15, 0x19, 0x11, 0x0E}},
    {'1', {0x04, 0x0C, 0x04, 0x04, 0x04, 0x04, 0x0E}},
    {'2', {0x0E, 0x11, 0x01, 0x02, 0x04, 0x08, 0x1F}},
    {'3', {0x1F, 0x02, 0x04, 0x02, 0x01, 0x11, 0x0E}},
    {'4', {0x02, 0x06, 0x0A, 0x12, 0x1F, 0x02, 0x02}},
    {'5', {0x1F, 0x10, 0x1E, 0x01, 0x01, 0x11, 0x0E}},
    {'6', {0x06, 0x08, 0x10, 0x1E, 0x11, 0x11, 0x0E}},
    {'7', {0x1F, 0x01, 0x02, 0x04, 0x08, 0x08, 0x08}},
    {'8', {0x0E, 0x11, 0x11, 0x0E, 0x11, 0x11, 0x0E}},
    {'9', {0x0E, 0x11, 0x11, 0x0F, 0x01, 0x02, 0x0C}},
    {'.', {0x00, 0x00, 0x00, 0x00, 0x00, 0x0C, 0x0C}},
    {'-', {0x00, 0x00, 0x00, 0x1F, 0x00, 0x00, 0x00}},
    {'m', {0x00, 0x00, 0x1A, 0x15, 0x15, 0x11, 0x11}},
    {' ', {0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00}},
}};

int text_width(const std::string& s, int scale) { return static_cast<int>(s.size()) * 6 * scale - scale; }
int text_height(int scale) { return 7 * scale; }

// Draws s with its top-left corner at (x, y).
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

void fill_disc(RgbImage& img, double cx, double cy, double r, Rgb c) {
  const int x0 = static_cast<int>(std::floor(cx - r)), x1 = static_cast<int>(std::ceil(cx + r));
  const int y0 = static_cast<int>(std::floor(cy - r)), y1 = static_cast<int>(std::ceil(cy + r));
  for (int y = y0; y <= y1; ++y)
    for (int x = x0; x <= x1; ++x) {
      const double dx = x + 0.5 - cx, dy = y + 0.5 - cy;
      if (dx * dx + dy * dy <= r * r) img.set(x, y, c);
    }
}

// A thick segment drawn as discs along it, one per half pixel.
void draw_line(RgbImage& img, const Eigen::Vector2d& a, const Eigen::Vector2d& b, double half_width, Rgb c) {
  const double len = (b - a).norm();
  const int steps = std::max(1, static_cast<int>(std::ceil(len * 2.0)));
  for (int i = 0; i <= steps; ++i) {
    const Eigen::Vector2d p = a + (b - a) * (static_cast<double>(i) / steps);
    fill_disc(img, p.x(), p.y(), half_width, c);
  }
}

// The "nice" length 1, 2 or 5 x 10^k closest below `target`.
double nice_length(double target) {
  const double p = std::pow(10.0, std::floor(std::log10(target)));
  for (double m : {5.0, 2.0, 1.0})
    if (m * p <= target) return m * p;
  return p;
}

std::string format_metres(double v) {
  char buf[32];
  if (std::abs(v) >= 10.0 || v == std::round(v))
    std::snprintf(buf, sizeof(buf), "%.0f", v);
  else if (std::abs(v) >= 1.0)
    std::snprintf(buf, sizeof(buf), "%.1f", v);
  else
    std::snprintf(buf, sizeof(buf), "%.2f", v);
  std::string s = buf;
  return s == "-0" ? "0" : s;
}

double percentile(std::vector<double> v, double q) {
  const auto k = static_cast<std::size_t>(std::clamp(q, 0.0, 1.0) * static_cast<double>(v.size() - 1));
  std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(k), v.end());
  return v[k];
}

}  // namespace

Colormap colormap_from_name(const std::string& name) {
  if (name == "turbo") return Colormap::kTurbo;
  if (name == "viridis") return Colormap::kViridis;
  throw InvalidArgument("colormap '" + name + "' is unknown (allowed: turbo, viridis)");
}

Rgb colormap_rgb(Colormap map, double t) {
  t = std::isnan(t) ? 0.0 : std::clamp(t, 0.0, 1.0);
  if (map == Colormap::kTurbo) {
    // Mikhailov 2019, the published degree-5 polynomial approximation.
    const double r = 0.13572138 + t * (4.61539260 + t * (-42.66032258 + t * (132.13108234 + t * (-152.94239396 + t * 59.28637943))));
    const double g = 0.09140261 + t * (2.19418839 + t * (4.84296658 + t * (-14.18503333 + t * (4.27729857 + t * 2.82956604))));
    const double b = 0.10667330 + t * (12.64194608 + t * (-60.58204836 + t * (110.36276771 + t * (-89.90310912 + t * 27.34824973))));
    return {to_byte(r), to_byte(g), to_byte(b)};
  }
  // matplotlib's viridis sampled at t = 0, 1/8, ..., 1.
  static constexpr std::array<std::array<double, 3>, 9> kViridis = {{{68, 1, 84},
                                                                     {71, 44, 122},
                                                                     {59, 81, 139},
                                                                     {44, 113, 142},
                                                                     {33, 144, 141},
                                                                     {39, 173, 129},
                                                                     {92, 200, 99},
                                                                     {170, 220, 50},
                                                                     {253, 231, 37}}};
  const double s = t * 8.0;
  const auto i = std::min<std::size_t>(static_cast<std::size_t>(s), 7);
  const double f = s - static_cast<double>(i);
  std::array<double, 3> c{};
  for (std::size_t k = 0; k < 3; ++k) c[k] = (kViridis[i][k] * (1.0 - f) + kViridis[i + 1][k] * f) / 255.0;
  return {to_byte(c[0]), to_byte(c[1]), to_byte(c[2])};
}

void TopViewOptions::validate() const {
  if (!(resolution >= 0.0 && resolution <= 1000.0))
    throw InvalidArgument("resolution = " + std::to_string(resolution) +
                          " is out of range [0, 1000] m per pixel (0 = fit to width x height)");
  require_in_range("width", width, 64, kMaxImageSide);
  require_in_range("height", height, 64, kMaxImageSide);
  require_in_range("margin", margin, 0, 1000);
  require_in_range("point_size", point_size, 1, 32);
  if (resolution == 0.0 && (2 * margin >= width - 16 || 2 * margin >= height - 16))
    throw InvalidArgument("margin = " + std::to_string(margin) + " leaves no room in a " + std::to_string(width) +
                          " x " + std::to_string(height) + " image (need 2 * margin < size - 16)");
  if (!std::isnan(z_min) && !std::isnan(z_max) && z_min > z_max)
    throw InvalidArgument("z_min = " + std::to_string(z_min) + " is above z_max = " + std::to_string(z_max));
  if (!std::isnan(colour_low) && !std::isnan(colour_high) && colour_low >= colour_high)
    throw InvalidArgument("colour_low = " + std::to_string(colour_low) + " must be below colour_high = " +
                          std::to_string(colour_high));
}

TopView render_top_view(std::span<const Point3f> map_points, const std::vector<Transform>& poses,
                        const TopViewOptions& opt) {
  opt.validate();
  if (!opt.rejected.empty() && opt.rejected.size() != poses.size())
    throw InvalidArgument("top view: " + std::to_string(opt.rejected.size()) + " rejected flags for " +
                          std::to_string(poses.size()) + " poses (give one per pose, or none)");

  // Points within the height limits.
  const double lo_z = std::isnan(opt.z_min) ? -INFINITY : opt.z_min;
  const double hi_z = std::isnan(opt.z_max) ? INFINITY : opt.z_max;
  std::vector<std::uint32_t> drawn;
  drawn.reserve(map_points.size());
  for (std::size_t i = 0; i < map_points.size(); ++i) {
    const Point3f& p = map_points[i];
    if (!p.allFinite()) throw InvalidArgument("top view: map point " + std::to_string(i) + " is not finite");
    if (p.z() >= lo_z && p.z() <= hi_z) drawn.push_back(static_cast<std::uint32_t>(i));
  }
  if (drawn.empty() && poses.empty())
    throw InvalidArgument("top view: nothing to draw (no map points within the height limits and no poses)");

  // Extent of everything drawn, in metres.
  double x_min = INFINITY, x_max = -INFINITY, y_min = INFINITY, y_max = -INFINITY;
  auto extend = [&](double x, double y) {
    x_min = std::min(x_min, x);
    x_max = std::max(x_max, x);
    y_min = std::min(y_min, y);
    y_max = std::max(y_max, y);
  };
  for (std::uint32_t i : drawn) extend(map_points[i].x(), map_points[i].y());
  if (opt.draw_trajectory)
    for (const Transform& T : poses) extend(T.translation().x(), T.translation().y());
  if (!std::isfinite(x_min)) {  // poses only, not drawn: centre on them anyway
    for (const Transform& T : poses) extend(T.translation().x(), T.translation().y());
  }
  const double ex = std::max(x_max - x_min, 1e-6), ey = std::max(y_max - y_min, 1e-6);

  TopViewFrame f;
  f.margin = opt.margin;
  f.x_min = x_min;
  f.y_max = y_max;
  int w = 0, h = 0;
  if (opt.resolution > 0.0) {
    f.resolution = opt.resolution;
    const double need_w = std::ceil(ex / f.resolution) + 1 + 2 * opt.margin;
    const double need_h = std::ceil(ey / f.resolution) + 1 + 2 * opt.margin;
    if (need_w > kMaxImageSide || need_h > kMaxImageSide)
      throw InvalidArgument("top view: resolution = " + std::to_string(opt.resolution) + " m/px needs a " +
                            std::to_string(static_cast<long>(need_w)) + " x " +
                            std::to_string(static_cast<long>(need_h)) + " px image (at most " +
                            std::to_string(kMaxImageSide) + " per side); use a coarser resolution");
    w = static_cast<int>(need_w);
    h = static_cast<int>(need_h);
  } else {
    const int inner_w = opt.width - 2 * opt.margin - 1, inner_h = opt.height - 2 * opt.margin - 1;
    f.resolution = std::max(ex / inner_w, ey / inner_h);
    w = std::min(opt.width, static_cast<int>(std::ceil(ex / f.resolution)) + 1 + 2 * opt.margin);
    h = std::min(opt.height, static_cast<int>(std::ceil(ey / f.resolution)) + 1 + 2 * opt.margin);
  }

  TopView view{RgbImage(w, h, opt.background), f};
  RgbImage& img = view.image;

  // Colour range: given, or robust percentiles of the drawn heights.
  double c_lo = opt.colour_low, c_hi = opt.colour_high;
  if (!drawn.empty() && (std::isnan(c_lo) || std::isnan(c_hi))) {
    std::vector<double> z;
    z.reserve(drawn.size());
    for (std::uint32_t i : drawn) z.push_back(map_points[i].z());
    if (std::isnan(c_lo)) c_lo = percentile(z, 0.02);
    if (std::isnan(c_hi)) c_hi = percentile(std::move(z), 0.98);
  }
  if (std::isnan(c_lo)) c_lo = 0.0;
  if (std::isnan(c_hi) || c_hi <= c_lo) c_hi = c_lo + 1.0;
  view.frame.colour_low = c_lo;
  view.frame.colour_high = c_hi;

  // Height buffer: the highest point per pixel wins.
  std::vector<float> top(static_cast<std::size_t>(w) * static_cast<std::size_t>(h), -INFINITY);
  const int half = (opt.point_size - 1) / 2;
  for (std::uint32_t i : drawn) {
    const Eigen::Vector2d px = view.frame.pixel(map_points[i].x(), map_points[i].y());
    const int u0 = static_cast<int>(std::floor(px.x())) - half, v0 = static_cast<int>(std::floor(px.y())) - half;
    for (int v = v0; v < v0 + opt.point_size; ++v)
      for (int u = u0; u < u0 + opt.point_size; ++u) {
        if (!img.contains(u, v)) continue;
        float& t = top[static_cast<std::size_t>(v) * static_cast<std::size_t>(w) + static_cast<std::size_t>(u)];
        t = std::max(t, map_points[i].z());
      }
  }
  view.frame.points_drawn = drawn.size();
  for (int v = 0; v < h; ++v)
    for (int u = 0; u < w; ++u) {
      const float t = top[static_cast<std::size_t>(v) * static_cast<std::size_t>(w) + static_cast<std::size_t>(u)];
      if (t > -INFINITY) img.set(u, v, colormap_rgb(opt.colormap, (t - c_lo) / (c_hi - c_lo)));
    }

  // Trajectory: polyline, then a marker per pose (black rim, fill by status).
  if (opt.draw_trajectory && !poses.empty()) {
    const double line_half = std::max(1.0, std::min(w, h) / 600.0);
    const double marker_r = 2.5 * line_half + 1.0;
    for (std::size_t k = 1; k < poses.size(); ++k)
      draw_line(img, view.frame.pixel(poses[k - 1].translation().x(), poses[k - 1].translation().y()),
                view.frame.pixel(poses[k].translation().x(), poses[k].translation().y()), line_half,
                opt.trajectory_colour);
    for (std::size_t k = 0; k < poses.size(); ++k) {
      const Eigen::Vector2d p = view.frame.pixel(poses[k].translation().x(), poses[k].translation().y());
      const bool rejected = !opt.rejected.empty() && opt.rejected[k];
      fill_disc(img, p.x(), p.y(), marker_r + 1.0, opt.trajectory_colour);
      fill_disc(img, p.x(), p.y(), marker_r, rejected ? opt.rejected_colour : opt.pose_colour);
    }
  }

  // Scale bar (bottom left) and height legend (top right), on white boxes.
  if (opt.draw_scale_bar && w >= 160 && h >= 120) {
    const int scale = std::max(w, h) >= 1000 ? 2 : 1;
    const double bar_m = nice_length(0.2 * (w - 2 * opt.margin) * f.resolution);
    const int bar_px = std::max(1, static_cast<int>(std::lround(bar_m / f.resolution)));
    const std::string label = format_metres(bar_m) + " m";
    const int pad = 4 * scale;
    const int box_w = std::max(bar_px, text_width(label, scale)) + 2 * pad;
    const int box_h = text_height(scale) + 3 * pad + 3 * scale;
    const int bx = std::max(2, opt.margin / 2), by = h - std::max(2, opt.margin / 2) - box_h;
    const Rgb white{255, 255, 255}, black{0, 0, 0};
    fill_rect(img, bx, by, bx + box_w, by + box_h, white);
    draw_text(img, bx + pad, by + pad, label, scale, black);
    const int bar_y = by + 2 * pad + text_height(scale);
    fill_rect(img, bx + pad, bar_y, bx + pad + bar_px - 1, bar_y + 3 * scale - 1, black);
    fill_rect(img, bx + pad, bar_y - 2 * scale, bx + pad + scale - 1, bar_y, black);  // end ticks
    fill_rect(img, bx + pad + bar_px - scale, bar_y - 2 * scale, bx + pad + bar_px - 1, bar_y, black);

    if (!drawn.empty()) {
      const std::string hi_label = format_metres(c_hi) + " m", lo_label = format_metres(c_lo) + " m";
      const int strip_w = 10 * scale, strip_h = std::min(h / 3, 120 * scale);
      const int text_w = std::max(text_width(hi_label, scale), text_width(lo_label, scale));
      const int lw = strip_w + text_w + 3 * pad, lh = strip_h + 2 * pad;
      const int lx = w - std::max(2, opt.margin / 2) - lw, ly = std::max(2, opt.margin / 2);
      fill_rect(img, lx, ly, lx + lw, ly + lh, white);
      for (int i = 0; i < strip_h; ++i) {
        const Rgb c = colormap_rgb(opt.colormap, 1.0 - static_cast<double>(i) / std::max(1, strip_h - 1));
        fill_rect(img, lx + pad, ly + pad + i, lx + pad + strip_w - 1, ly + pad + i, c);
      }
      draw_text(img, lx + 2 * pad + strip_w, ly + pad, hi_label, scale, black);
      draw_text(img, lx + 2 * pad + strip_w, ly + pad + strip_h - text_height(scale), lo_label, scale, black);
    }
  }
  return view;
}

void write_top_view_png(const std::filesystem::path& path, std::span<const Point3f> map_points,
                        const std::vector<Transform>& poses, const TopViewOptions& options) {
  write_png(path, render_top_view(map_points, poses, options).image);
}

}  // namespace rescuemap
