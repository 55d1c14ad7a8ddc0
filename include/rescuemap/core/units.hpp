#pragma once
// Unit constants shared by the library, the apps and the tests. Angles inside
// the library are radians; `30.0 * kDeg` reads as "30 degrees" where a
// parameter is given in degrees at the edge (profiles, CLI, data sheets).

#include <numbers>

namespace rescuemap {

inline constexpr double kDeg = std::numbers::pi / 180.0;  // one degree in radians

}  // namespace rescuemap
