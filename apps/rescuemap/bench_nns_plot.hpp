#pragma once
// A small SVG line-plot writer for bench-nns (query time against number of
// queries, one line per library). Our own, no plotting dependency.

#include <filesystem>
#include <string>
#include <vector>

namespace rescuemap::app {

struct PlotSeries {
  std::string label;
  std::vector<double> x, y;  // same length, x ascending
};

struct PlotOptions {
  std::string title;
  std::string x_label = "number of queries";
  std::string y_label = "query time (ms)";
  bool log_y = false;  // logarithmic y axis (values <= 0 are clamped to the smallest positive one)
  int width = 800, height = 500;  // pixels
};

// The SVG text.
std::string render_svg_plot(const std::vector<PlotSeries>& series, const PlotOptions& options);
// Writes render_svg_plot() to a temporary file beside `path`, then renames it.
void write_svg_plot(const std::filesystem::path& path, const std::vector<PlotSeries>& series,
                    const PlotOptions& options);

}  // namespace rescuemap::app
