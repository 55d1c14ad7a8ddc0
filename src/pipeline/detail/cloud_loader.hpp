#pragma once
// Loads the clouds of one run with ScanLoadOptions: filters, the coordinate
// bound, the readers' warnings on stderr, and the run origin of georeferenced
// input (the first cloud's shift, then the same origin for every later one).

#include <filesystem>

#include <Eigen/Core>

#include "rescuemap/io/cloud_io.hpp"
#include "rescuemap/pipeline/source_options.hpp"

namespace rescuemap::pipeline::detail {

// The reader's options for ScanLoadOptions (filters, bound, columns, layout; no shift).
ReadOptions read_options(const ScanLoadOptions& options);

class CloudLoader {
 public:
  explicit CloudLoader(const ScanLoadOptions& options);
  PointCloud load(const std::filesystem::path& file);
  const Eigen::Vector3d& origin() const { return origin_; }
  bool origin_fixed() const { return fixed_; }

 private:
  ScanLoadOptions options_;
  ReadOptions read_;
  Eigen::Vector3d origin_ = Eigen::Vector3d::Zero();
  bool fixed_ = false;  // the first cloud has set the origin
};

}  // namespace rescuemap::pipeline::detail
