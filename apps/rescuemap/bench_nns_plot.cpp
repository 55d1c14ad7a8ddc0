#include "bench_nns_plot.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include <fmt/core.h>

#include "rescuemap/io/atomic_file.hpp"

namespace rescuemap::app {

namespace {
std::string escape(const std::string& s) {
  std::string out;
  for (const char c : s) {
    if (c == '<') out += "&lt;";
    else if (c == '>') out += "&gt;";
    else if (c == '&') out += "&amp;";
    else out += c;
  }
  return out;
}

// 1-2-5 tick step for a linear axis covering [lo, hi] with about n ticks.
double nice_step(double span, int n) {
  const double raw = span / std::max(1, n);
  const double mag = std::pow(10.0, std::floor(std::log10(raw)));
  for (const double m : {1.0, 2.0, 5.0, 10.0})
    if (raw <= m * mag) return m * mag;
  return 10 * mag;
}

const char* kColours[] = {"#1f77b4", "#d62728", "#2ca02c", "#ff7f0e", "#9467bd", "#8c564b", "#e377c2", "#7f7f7f"};
}  // namespace

std::string render_svg_plot(const std::vector<PlotSeries>& series, const PlotOptions& o) {
  double x_lo = std::numeric_limits<double>::infinity(), x_hi = -x_lo, y_lo = x_lo, y_hi = -x_lo;
  double y_min_pos = x_lo;
  for (const auto& s : series)
    for (std::size_t i = 0; i < s.x.size(); ++i) {
      x_lo = std::min(x_lo, s.x[i]);
      x_hi = std::max(x_hi, s.x[i]);
      y_lo = std::min(y_lo, s.y[i]);
      y_hi = std::max(y_hi, s.y[i]);
      if (s.y[i] > 0) y_min_pos = std::min(y_min_pos, s.y[i]);
    }
  if (!(x_hi >= x_lo)) x_lo = 0, x_hi = 1, y_lo = 0, y_hi = 1, y_min_pos = 1;
  if (x_hi == x_lo) x_hi = x_lo + 1;
  if (o.log_y) {
    if (!std::isfinite(y_min_pos)) y_min_pos = 1;
    y_lo = std::pow(10.0, std::floor(std::log10(y_min_pos)));
    y_hi = std::pow(10.0, std::ceil(std::log10(std::max(y_hi, y_lo * 10))));
  } else {
    y_lo = 0;
    if (!(y_hi > 0)) y_hi = 1;
    y_hi *= 1.05;
  }
  const double left = 80, right = 180, top = 40, bottom = 60;
  const double pw = o.width - left - right, ph = o.height - top - bottom;
  auto px = [&](double x) { return left + (x - x_lo) / (x_hi - x_lo) * pw; };
  auto py = [&](double y) {
    if (o.log_y) {
      const double v = std::log10(std::max(y, y_min_pos));
      return top + ph - (v - std::log10(y_lo)) / (std::log10(y_hi) - std::log10(y_lo)) * ph;
    }
    return top + ph - (y - y_lo) / (y_hi - y_lo) * ph;
  };
  std::string svg = fmt::format(
      "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{}\" height=\"{}\" font-family=\"sans-serif\" "
      "font-size=\"12\">\n<rect width=\"100%\" height=\"100%\" fill=\"white\"/>\n",
      o.width, o.height);
  svg += fmt::format("<text x=\"{}\" y=\"22\" font-size=\"15\" text-anchor=\"middle\">{}</text>\n", left + pw / 2,
                     escape(o.title));
  svg += fmt::format("<rect x=\"{}\" y=\"{}\" width=\"{}\" height=\"{}\" fill=\"none\" stroke=\"black\"/>\n", left,
                     top, pw, ph);
  // x ticks
  const double xs = nice_step(x_hi - x_lo, 8);
  for (double x = std::ceil(x_lo / xs) * xs; x <= x_hi + 1e-9; x += xs) {
    svg += fmt::format("<line x1=\"{0:.1f}\" y1=\"{1:.1f}\" x2=\"{0:.1f}\" y2=\"{2:.1f}\" stroke=\"#ddd\"/>\n", px(x),
                       top, top + ph);
    svg += fmt::format("<text x=\"{:.1f}\" y=\"{:.1f}\" text-anchor=\"middle\">{:g}</text>\n", px(x), top + ph + 16,
                       x);
  }
  // y ticks
  if (o.log_y) {
    for (double y = y_lo; y <= y_hi * 1.0001; y *= 10) {
      svg += fmt::format("<line x1=\"{:.1f}\" y1=\"{:.1f}\" x2=\"{:.1f}\" y2=\"{:.1f}\" stroke=\"#ddd\"/>\n", left,
                         py(y), left + pw, py(y));
      svg += fmt::format("<text x=\"{:.1f}\" y=\"{:.1f}\" text-anchor=\"end\">{:g}</text>\n", left - 6, py(y) + 4, y);
    }
  } else {
    const double ys = nice_step(y_hi - y_lo, 6);
    for (double y = 0; y <= y_hi + 1e-9; y += ys) {
      svg += fmt::format("<line x1=\"{:.1f}\" y1=\"{:.1f}\" x2=\"{:.1f}\" y2=\"{:.1f}\" stroke=\"#ddd\"/>\n", left,
                         py(y), left + pw, py(y));
      svg += fmt::format("<text x=\"{:.1f}\" y=\"{:.1f}\" text-anchor=\"end\">{:g}</text>\n", left - 6, py(y) + 4, y);
    }
  }
  svg += fmt::format("<text x=\"{:.1f}\" y=\"{:.1f}\" text-anchor=\"middle\">{}</text>\n", left + pw / 2,
                     static_cast<double>(o.height) - 18, escape(o.x_label));
  svg += fmt::format(
      "<text x=\"20\" y=\"{0:.1f}\" text-anchor=\"middle\" transform=\"rotate(-90 20 {0:.1f})\">{1}</text>\n",
      top + ph / 2, escape(o.y_label + (o.log_y ? " (log)" : "")));
  for (std::size_t s = 0; s < series.size(); ++s) {
    const char* colour = kColours[s % (sizeof(kColours) / sizeof(kColours[0]))];
    std::string pts;
    for (std::size_t i = 0; i < series[s].x.size(); ++i)
      pts += fmt::format("{:.1f},{:.1f} ", px(series[s].x[i]), py(series[s].y[i]));
    svg += fmt::format("<polyline fill=\"none\" stroke=\"{}\" stroke-width=\"2\" points=\"{}\"/>\n", colour, pts);
    const double ly = top + 14 + 18 * static_cast<double>(s);
    svg += fmt::format("<line x1=\"{0:.1f}\" y1=\"{1:.1f}\" x2=\"{2:.1f}\" y2=\"{1:.1f}\" stroke=\"{3}\" "
                       "stroke-width=\"2\"/>\n<text x=\"{4:.1f}\" y=\"{5:.1f}\">{6}</text>\n",
                       left + pw + 12, ly, left + pw + 36, colour, left + pw + 42, ly + 4, escape(series[s].label));
  }
  svg += "</svg>\n";
  return svg;
}

void write_svg_plot(const std::filesystem::path& path, const std::vector<PlotSeries>& series,
                    const PlotOptions& options) {
  write_file_atomic(path, render_svg_plot(series, options));
}

}  // namespace rescuemap::app
