#pragma once
// The ground a robot stood on. A scanner on a robot never sees the ground under the
// robot and little of it around: a nodding scanner 0.45 m up whose lowest beam points
// 20° down meets the floor 1.2 m away, so with stops 1 m apart the cells around every
// stop stay unknown, and each footprint that reaches them is judged only partly known
// (risky). But the robot stood there: its tracks or wheels were on the ground, in the
// plane of its base. Elevation mappers use that knowledge: elevation_mapping_cupy (Miki
// et al., "Elevation Mapping for Locomotion and Navigation using GPU", IROS 2022)
// initialises the map around the robot from the height of its base or footprint frame
// (`initialize_frame_id`). Here the cells within `radius` of the base that no scan saw
// get points on the base plane, tilted with the robot's roll and pitch, so a stop on a
// ramp fills a ramp.

#include <cstddef>
#include <span>

#include "rescuemap/core/transform.hpp"
#include "rescuemap/terrain/elevation_map.hpp"

namespace rescuemap {

// Fills the cells of `map` within `radius` (m, in the base plane) of each T_map_base
// (the robot's base frame: origin on the ground under the robot, z up) that hold no
// points yet, with four points per cell on the base plane (ElevationMap::insert_fill). Cells
// that a scan saw are never changed, and a scan inserted later replaces a filled cell, so it
// may be called after the scans (the terrain command) or between them with every stop so far
// (serve's live layer): the same map at the end, except where the discs of two stops overlap
// and the later stop came after a call (there the cell keeps the earlier stop's plane alone).
// Returns the cells newly filled.
// radius in [0, 10] m (0: nothing); throws InvalidArgument otherwise.
std::size_t fill_stand_footprints(ElevationMap& map, std::span<const Transform> T_map_base, double radius);

}  // namespace rescuemap
