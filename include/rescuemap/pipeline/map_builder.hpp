#pragma once
// What a mapping session (pipeline/mapping_session.hpp) needs from a mapper.
// rescuemap::Mapper (mapping/mapper.hpp) is the real one (make_mapper, or
// borrow_mapper for a Mapper the caller keeps, as `map` does for its report);
// tests use small fakes so the session, the sinks and the publisher are checked
// on their own.

#include <cstdint>
#include <memory>
#include <span>
#include <string>

#include "rescuemap/mapping/mapper.hpp"

namespace rescuemap::pipeline {

class MapBuilder {
 public:
  virtual ~MapBuilder() = default;
  virtual const ScanReport& add_scan(ScanInput scan) = 0;
  virtual void finish() = 0;
  virtual std::size_t num_scans() const = 0;
  virtual Transform pose(int index) const = 0;
  virtual double stamp(int index) const = 0;  // s: the input's stamp (a bag's clock), or the scan index
  virtual const PointCloud& scan_cloud(int index) const = 0;
  virtual std::span<const Point3f> map_points() const = 0;
  virtual std::uint64_t pose_version() const = 0;
  virtual std::string strategy() const = 0;
  // Apply work the builder holds for the next scan now (Mapper::settle_loop_detection:
  // the last scan's loop detection with loop.async). The session calls it on a paced
  // run when no scan is waiting, so a live viewer sees a closure without waiting for
  // the robot's next scan. Default: nothing held.
  virtual void settle() {}
};

// Wraps rescuemap::Mapper (validates params).
std::unique_ptr<MapBuilder> make_mapper(const MapperParams& params);
// A Mapper owned by the caller, which must outlive the builder.
std::unique_ptr<MapBuilder> borrow_mapper(Mapper& mapper);

}  // namespace rescuemap::pipeline
