#pragma once
// The files `rescuemap terrain` writes (docs/terrain.md describes each):
// PNG top views with legend and scale bar, a ROS map_server PGM + YAML, an
// ENVI-style float32 raw grid with its text header, and JSON statistics.

#include <filesystem>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <nlohmann/json.hpp>

#include "rescuemap/io/png_image.hpp"
#include "rescuemap/terrain/elevation_map.hpp"
#include "rescuemap/terrain/traversability.hpp"

namespace rescuemap::app {

// Fill colours of the classes in the PNG (also listed in docs/terrain.md).
Rgb terrain_class_colour(TerrainClass c);

// elevation.png: heights on the turbo colormap (2nd-98th percentile), unknown
// cells grey, scan origins as dots, scale bar and height legend (top_view.hpp).
void write_elevation_png(const std::filesystem::path& path, const ElevationGrid& grid,
                         const std::vector<Eigen::Vector3d>& origins);
// traversability.png: free green, risky orange, blocked red, unknown grey, with
// a class legend and a scale bar.
void write_traversability_png(const std::filesystem::path& path, const TraversabilityGrid& grid,
                              const std::vector<Eigen::Vector3d>& origins);
// traversability.pgm + .yaml (ROS map_server, trinary): blocked 0, unknown 205,
// free 254, risky 254 − round(48·cost) (free for map_server, darker with cost).
void write_map_server(const std::filesystem::path& pgm, const std::filesystem::path& yaml, const TraversabilityGrid& grid);
// terrain.raw + terrain.hdr: ENVI band-sequential little-endian float32 with
// 11 bands (height min max mean variance count slope_deg step roughness cost class),
// top row north, "map info" with the north-west corner and the cell size.
void write_raw_grid(const std::filesystem::path& raw, const std::filesystem::path& hdr, const ElevationGrid& e,
                    const TraversabilityGrid& t);
nlohmann::json terrain_statistics(const ElevationGrid& e, const TraversabilityGrid& t);

}  // namespace rescuemap::app
