#pragma once
// A top view of a 3D map as a picture (like the thesis's figures 5.4-5.6):
// map points projected on the x-y plane (looking down the z axis, x to the
// right, y up), coloured by height with a perceptual colormap; the trajectory
// as a polyline with every scan pose marked (rejected scans in another
// colour); a scale bar in metres and a height legend.
//
// Where several points fall into one pixel the highest one is shown (what a
// camera above the map would see), so use z_max to cut away ceilings indoors.

#include <filesystem>
#include <limits>
#include <span>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "rescuemap/core/point_cloud.hpp"
#include "rescuemap/core/transform.hpp"
#include "rescuemap/io/png_image.hpp"

namespace rescuemap {

enum class Colormap {
  kTurbo,    // Mikhailov, "Turbo, an improved rainbow colormap", Google AI blog 2019 (polynomial fit)
  kViridis,  // van der Walt & Smith, matplotlib 2015 (piecewise linear through 9 samples)
};
// "turbo" / "viridis" <-> Colormap; throws InvalidArgument naming the allowed values.
Colormap colormap_from_name(const std::string& name);
// Colour of t in [0, 1] (clamped).
Rgb colormap_rgb(Colormap map, double t);

struct TopViewOptions {
  static constexpr double kUnset = std::numeric_limits<double>::quiet_NaN();

  double resolution = 0.0;    // m per pixel, (0, 1000]; 0 = fit the map into width x height
  int width = 1200;           // px, fit mode: largest image width, [64, 16384]
  int height = 900;           // px, fit mode: largest image height, [64, 16384]
  int margin = 24;            // px of background around the map, [0, 1000]
  int point_size = 1;         // px, side of the square drawn per point, [1, 32]
  double z_min = kUnset;      // m, points below are not drawn (NaN = no limit)
  double z_max = kUnset;      // m, points above are not drawn (NaN = no limit)
  double colour_low = kUnset;   // m, height at the low end of the colormap (NaN = 2nd percentile)
  double colour_high = kUnset;  // m, height at the high end (NaN = 98th percentile)
  Colormap colormap = Colormap::kTurbo;
  bool draw_trajectory = true;  // polyline through the poses + a marker per pose
  bool draw_scale_bar = true;   // scale bar (metres) and height legend
  std::vector<bool> rejected;   // empty, or one flag per pose: rejected scans get the reject colour
  Rgb background{255, 255, 255};
  Rgb trajectory_colour{20, 20, 20};
  Rgb pose_colour{255, 255, 255};    // marker fill of accepted scans (black rim)
  Rgb rejected_colour{255, 0, 255};  // marker fill of rejected scans (magenta: not in turbo or viridis)

  // Throws InvalidArgument naming the field and its allowed range.
  void validate() const;
};

// Where the map sits in the picture: pixel (u, v) of world (x, y) is
// u = (x − x_min)/resolution + margin, v = (y_max − y)/resolution + margin.
struct TopViewFrame {
  double resolution = 0.0;  // m per pixel
  double x_min = 0.0, y_max = 0.0;
  int margin = 0;
  double colour_low = 0.0, colour_high = 0.0;  // m, the height range the colormap spans
  std::size_t points_drawn = 0;
  Eigen::Vector2d pixel(double x, double y) const {
    return {(x - x_min) / resolution + margin, (y_max - y) / resolution + margin};
  }
};

struct TopView {
  RgbImage image;
  TopViewFrame frame;
};

// Throws InvalidArgument when there is nothing to draw (no points within the z
// limits and no poses), for non-finite points, a rejected list of the wrong
// size, or a fixed resolution that would need an image larger than 16384 px.
TopView render_top_view(std::span<const Point3f> map_points, const std::vector<Transform>& poses,
                        const TopViewOptions& options);

// render_top_view() then write_png() (temporary file + rename).
void write_top_view_png(const std::filesystem::path& path, std::span<const Point3f> map_points,
                        const std::vector<Transform>& poses, const TopViewOptions& options);

}  // namespace rescuemap
