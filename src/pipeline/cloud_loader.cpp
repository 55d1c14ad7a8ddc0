#include "detail/cloud_loader.hpp"

#include <fmt/core.h>

#include "rescuemap/core/error.hpp"

namespace rescuemap::pipeline {

void ScanLoadOptions::validate() const {
  require_in_range("input.min_range", min_range, 0.0, 1e4);
  require_in_range("input.max_range", max_range, 0.0, 1e4);
  if (max_range > 0.0 && max_range <= min_range)
    throw InvalidArgument("input.max_range must be larger than input.min_range (or 0 = off)");
  require_in_range("input.max_abs_coordinate", max_abs_coordinate, 0.0, 1e12);
  bin_layout.validate();
}

namespace detail {

ReadOptions read_options(const ScanLoadOptions& options) {
  options.validate();
  ReadOptions r;
  r.min_range = options.min_range;
  r.max_range = options.max_range;
  r.drop_zero = options.drop_zero;
  r.drop_non_finite = true;
  r.max_abs_coordinate = options.max_abs_coordinate;
  r.columns = options.columns;
  r.bin_layout = options.bin_layout;
  r.validate();
  return r;
}

CloudLoader::CloudLoader(const ScanLoadOptions& options) : options_(options), read_(read_options(options)) {}

PointCloud CloudLoader::load(const std::filesystem::path& file) {
  ReadOptions ro = read_;
  if (options_.shift_large_coordinates) {
    // The first cloud decides the run's origin (kAuto: whole metres, only for
    // coordinates a float cannot hold to 0.1 mm); every later one uses it.
    ro.shift = fixed_ ? ReadOptions::Shift::kFixed : ReadOptions::Shift::kAuto;
    ro.origin = origin_;
  }
  ReadStats st;
  PointCloud c = read_cloud(file, ro, &st);
  if (options_.shift_large_coordinates && !fixed_) {
    origin_ = st.origin;
    fixed_ = true;
  }
  if (options_.print_warnings) {
    for (const std::string& w : st.warnings) fmt::print(stderr, "warning: {}\n", w);
    if (st.dropped_out_of_bound > 0)
      fmt::print(stderr, "warning: {}: {} of {} points beyond |coordinate| {} m (or non-finite) dropped\n",
                 file.string(), st.dropped_out_of_bound, st.read, ro.max_abs_coordinate);
  }
  return c;
}

}  // namespace detail
}  // namespace rescuemap::pipeline
