#include "rescuemap/pipeline/map_builder.hpp"

#include <memory>
#include <utility>

namespace rescuemap::pipeline {

namespace {

// Owns its Mapper (make_mapper) or borrows one (borrow_mapper).
class MapperBuilder final : public MapBuilder {
 public:
  explicit MapperBuilder(const MapperParams& params)
      : owned_(std::make_unique<Mapper>(params)), mapper_(*owned_), strategy_(strategy_name(params.strategy)) {}
  explicit MapperBuilder(Mapper& mapper) : mapper_(mapper), strategy_(strategy_name(mapper.params().strategy)) {}
  const ScanReport& add_scan(ScanInput scan) override { return mapper_.add_scan(std::move(scan)); }
  void finish() override { mapper_.finish(); }
  std::size_t num_scans() const override { return mapper_.num_scans(); }
  Transform pose(int index) const override { return mapper_.pose(index); }
  const PointCloud& scan_cloud(int index) const override { return mapper_.scan_cloud(index); }
  std::span<const Point3f> map_points() const override { return mapper_.map_points(); }
  std::uint64_t pose_version() const override { return mapper_.pose_version(); }
  double stamp(int index) const override { return mapper_.stamp(index); }
  std::string strategy() const override { return strategy_; }
  void settle() override { mapper_.settle_loop_detection(); }

 private:
  std::unique_ptr<Mapper> owned_;
  Mapper& mapper_;
  std::string strategy_;
};

}  // namespace

std::unique_ptr<MapBuilder> make_mapper(const MapperParams& params) {
  return std::make_unique<MapperBuilder>(params);
}

std::unique_ptr<MapBuilder> borrow_mapper(Mapper& mapper) { return std::make_unique<MapperBuilder>(mapper); }

}  // namespace rescuemap::pipeline
