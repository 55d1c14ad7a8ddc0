#include "rescuemap/server/map_builder.hpp"

namespace rescuemap::server {

namespace {

class MapperBuilder final : public MapBuilder {
 public:
  explicit MapperBuilder(const MapperParams& params) : mapper_(params), strategy_(strategy_name(params.strategy)) {}
  const ScanReport& add_scan(ScanInput scan) override { return mapper_.add_scan(std::move(scan)); }
  void finish() override { mapper_.finish(); }
  std::size_t num_scans() const override { return mapper_.num_scans(); }
  Transform pose(int index) const override { return mapper_.pose(index); }
  const PointCloud& scan_cloud(int index) const override { return mapper_.scan_cloud(index); }
  std::span<const Point3f> map_points() const override { return mapper_.map_points(); }
  std::uint64_t pose_version() const override { return mapper_.pose_version(); }
  std::string strategy() const override { return strategy_; }

 private:
  Mapper mapper_;
  std::string strategy_;
};

}  // namespace

std::unique_ptr<MapBuilder> make_mapper(const MapperParams& params) {
  return std::make_unique<MapperBuilder>(params);
}

}  // namespace rescuemap::server
