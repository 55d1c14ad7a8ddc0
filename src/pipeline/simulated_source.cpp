// The simulated robot as a scan source (sim/robot_run.hpp), directly or through
// its raw 2D data and 3D assembly (what mapping3DPlayback does).

#include <algorithm>
#include <memory>

#include <fmt/core.h>

#include "rescuemap/pipeline/sources.hpp"
#include "rescuemap/sensor/assembly.hpp"
#include "rescuemap/sensor/raw_stop.hpp"
#include "rescuemap/sim/robot_run.hpp"

namespace rescuemap::pipeline {

namespace {

class SimulatedSource final : public ScanSource {
 public:
  SimulatedSource(const SimulationParams& params, std::uint64_t seed, std::size_t max_scans, bool raw)
      : run_(params, seed),
        n_(max_scans == 0 ? run_.num_stops() : std::min(run_.num_stops(), max_scans)),
        raw_(raw) {}
  std::optional<SourceScan> next() override {
    if (next_ >= n_) return std::nullopt;
    SourceScan s;
    s.source_index = next_;
    s.number = static_cast<int>(next_);
    s.name = scan_name(s.number);
    if (raw_) {
      // The robot's own path: 2D scans + actuator readings -> 3D (sensor/assembly.hpp).
      const RawStop stop = run_.raw_stop(next_);
      s.input.cloud = assemble_stop(stop).cloud;
      s.input.T_odom_scan = T_odom_robot(stop);
      s.input.stamp = stop.stamp;
    } else {
      SimulatedStop stop = run_.stop(next_);
      s.input.cloud = std::move(stop.cloud);
      s.input.T_odom_scan = stop.T_odom_robot;
      s.input.stamp = stop.stamp;
    }
    ++next_;
    return s;
  }
  void skip_to(std::size_t index) override { next_ = index; }
  std::size_t size() const override { return n_; }
  std::string describe() const override {
    return fmt::format("simulated robot{} (seed {}, {} stops)", raw_ ? ", raw 2D data + 3D assembly" : "",
                       run_.seed(), n_);
  }
  std::string kind() const override { return raw_ ? "simulation-raw" : "simulation"; }
  bool live() const override { return true; }

 private:
  RobotRun run_;
  std::size_t n_;
  bool raw_;
  std::size_t next_ = 0;
};

}  // namespace

std::unique_ptr<ScanSource> make_simulated_source(const SimulationParams& params, std::uint64_t seed,
                                                  std::size_t max_scans, bool raw) {
  return std::make_unique<SimulatedSource>(params, seed, max_scans, raw);
}

}  // namespace rescuemap::pipeline
