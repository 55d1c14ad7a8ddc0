#pragma once
// The 2D laser scanner (Hokuyo URG class, SYSTEM.md §1) and the data it reports.
//
// A 2D scan is a fan of beams in the scanner's x-y plane: beam j points at
// azimuth angle_min + j·angle_increment about the scanner's z axis (x forward,
// counter-clockwise positive) and is measured time_increment·j after the scan's
// stamp (the mirror turns while it scans). Ranges are metres; a reading outside
// [range_min, range_max] (including the scanner's "no return" codes 0 and
// above-maximum) is invalid and 3D assembly drops it.

#include <cstddef>
#include <cstdint>
#include <vector>

namespace rescuemap {

class Rng;

// What a consumer of 2D scans needs to turn ranges into points.
struct ScanGeometry {
  double angle_min = 0.0;        // rad, azimuth of beam 0
  double angle_increment = 0.0;  // rad between beams
  double time_increment = 0.0;   // s between beams
  double range_min = 0.0;        // m, shorter readings are invalid
  double range_max = 0.0;        // m, longer readings are invalid
  std::size_t num_beams = 0;

  double beam_angle(std::size_t j) const { return angle_min + angle_increment * static_cast<double>(j); }
  bool valid(float range) const { return range >= range_min && range <= range_max; }  // NaN -> false
};

struct Scan2D {
  double stamp = 0.0;         // s, time of beam 0
  std::vector<float> ranges;  // m, one per beam
};

// How the scanner reports a beam that saw nothing (or whose echo was lost).
enum class NoReturn : std::uint8_t {
  kZero,      // range 0 (Hokuyo error codes are all below range_min)
  kAboveMax,  // range_max + 1 m (SICK style "max range" readings)
};

struct LaserScannerParams {
  double fov_deg = 240.0;          // total field of view, centred on the scanner's x axis
  double step_deg = 0.36;          // angular resolution
  double range_min = 0.02;         // m
  double range_max = 5.6;          // m
  // 2D scans per second. The thesis gives 240° at 0.36° (667 beams), a 9 s sweep
  // and "about 100,000 points" per 3D scan (SYSTEM.md §1) but no scan rate; 20 Hz
  // gives 180 lines (120,060 beams), about 110k valid points in the default arena
  // (40 Hz gave ~220k), and a vertical step of 0.5°, close to the 0.36° across.
  double scan_rate_hz = 20.0;
  double mirror_fraction = 2.0 / 3.0;  // part of a mirror turn spent measuring the FOV (240°/360°)
  double noise_sigma_near = 0.01;  // m, range noise sigma up to noise_near_limit
  double noise_near_limit = 1.0;   // m
  double noise_relative_far = 0.01;  // sigma as a fraction of the range beyond noise_near_limit
  double range_resolution = 0.001;   // m, readings are quantised to this (Hokuyo: mm); 0 = off
  double dropout_probability = 0.002;  // chance that a beam with a target reports no return
  NoReturn no_return = NoReturn::kZero;
  bool noise = true;  // false: exact ranges (tests), dropouts off too

  void validate() const;  // throws InvalidArgument naming the field and its range
  ScanGeometry geometry() const;
  double range_sigma(double range) const;  // m, the noise model above
  // The reading for a beam whose true distance to the first surface is
  // `true_range` (+infinity: nothing hit). Applies noise, quantisation, dropouts,
  // the range window and the no-return code.
  float measure(double true_range, Rng& rng) const;
  float no_return_value() const;
};

}  // namespace rescuemap
