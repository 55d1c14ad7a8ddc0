#include "rescuemap/server/scan_source.hpp"

#include <algorithm>
#include <utility>

#include <fmt/core.h>

#include "rescuemap/core/error.hpp"
#include "rescuemap/io/cloud_io.hpp"
#include "rescuemap/io/pose_io.hpp"
#include "rescuemap/io/raw_log.hpp"
#include "rescuemap/io/scan_directory.hpp"
#include "rescuemap/sensor/raw_stop.hpp"
#include "rescuemap/sim/robot_run.hpp"

namespace rescuemap::server {

namespace {

std::size_t limit(std::size_t n, std::size_t max_scans) { return max_scans == 0 ? n : std::min(n, max_scans); }

class SimulatedSource final : public ScanSource {
 public:
  SimulatedSource(const SimulationParams& params, std::uint64_t seed, std::size_t max_scans, bool raw)
      : run_(params, seed), n_(limit(run_.num_stops(), max_scans)), raw_(raw) {}
  std::optional<SourceScan> next() override {
    if (next_ >= n_) return std::nullopt;
    SourceScan s;
    s.source_index = next_;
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
  bool live() const override { return true; }

 private:
  RobotRun run_;
  std::size_t n_;
  bool raw_;
  std::size_t next_ = 0;
};

class MemorySource final : public ScanSource {
 public:
  MemorySource(std::vector<DumpScan> scans, std::string name) : scans_(std::move(scans)), name_(std::move(name)) {}
  std::optional<SourceScan> next() override {
    if (next_ >= scans_.size()) return std::nullopt;
    DumpScan& d = scans_[next_];
    SourceScan s;
    s.source_index = static_cast<std::size_t>(std::max(d.index, 0));
    s.input.cloud = std::move(d.cloud);
    s.input.T_odom_scan = d.T_odom_scan;
    s.input.stamp = d.stamp;
    ++next_;
    return s;
  }
  void skip_to(std::size_t index) override {
    next_ = static_cast<std::size_t>(
        std::find_if(scans_.begin(), scans_.end(), [&](const DumpScan& d) { return d.index >= static_cast<int>(index); }) -
        scans_.begin());
  }
  std::size_t size() const override { return scans_.size(); }
  std::string describe() const override { return fmt::format("{} ({} scans)", name_, scans_.size()); }

 private:
  std::vector<DumpScan> scans_;
  std::string name_;
  std::size_t next_ = 0;
};

class DirectorySource final : public ScanSource {
 public:
  DirectorySource(const std::filesystem::path& dir, std::size_t max_scans) : dir_(dir) {
    entries_ = list_scan_directory(dir);
    entries_.resize(limit(entries_.size(), max_scans));
  }
  std::optional<SourceScan> next() override {
    if (next_ >= entries_.size()) return std::nullopt;
    const ScanEntry& e = entries_[next_];
    SourceScan s;
    s.source_index = next_;
    ReadOptions opt;
    opt.drop_zero = true;
    opt.drop_non_finite = true;
    // A point at 1e30 would stop the mapper mid-run: dropped and counted at load (docs/io.md).
    opt.max_abs_coordinate = kDefaultCoordinateBound;
    ReadStats st;
    s.input.cloud = read_cloud(e.cloud, opt, &st);
    if (st.dropped_out_of_bound > 0)
      fmt::print(stderr, "serve: warning: {}: {} of {} points beyond |coordinate| {} m dropped\n", e.cloud.string(),
                 st.dropped_out_of_bound, st.read, opt.max_abs_coordinate);
    s.input.T_odom_scan = e.pose.empty() ? Transform::Identity() : read_pose(e.pose);
    s.input.stamp = static_cast<double>(e.number);
    ++next_;
    return s;
  }
  void skip_to(std::size_t index) override { next_ = index; }
  std::size_t size() const override { return entries_.size(); }
  std::string describe() const override { return fmt::format("scan directory {} ({} scans)", dir_.string(), entries_.size()); }

 private:
  std::filesystem::path dir_;
  std::vector<ScanEntry> entries_;
  std::size_t next_ = 0;
};

class RawLogSource final : public ScanSource {
 public:
  RawLogSource(const std::filesystem::path& log, std::size_t max_scans) : log_(log), stops_(read_raw_log(log)) {
    stops_.resize(limit(stops_.size(), max_scans));
  }
  std::optional<SourceScan> next() override {
    if (next_ >= stops_.size()) return std::nullopt;
    const RawStop& stop = stops_[next_];
    SourceScan s;
    s.source_index = next_;
    s.input.cloud = assemble_stop(stop).cloud;
    s.input.T_odom_scan = T_odom_robot(stop);
    s.input.stamp = stop.stamp;
    ++next_;
    return s;
  }
  void skip_to(std::size_t index) override { next_ = index; }
  std::size_t size() const override { return stops_.size(); }
  std::string describe() const override {
    return fmt::format("raw log {} ({} stops, 3D assembly)", log_.string(), stops_.size());
  }

 private:
  std::filesystem::path log_;
  std::vector<RawStop> stops_;
  std::size_t next_ = 0;
};

class ChainedSource final : public ScanSource {
 public:
  ChainedSource(std::unique_ptr<ScanSource> a, std::unique_ptr<ScanSource> b, std::size_t b_start)
      : a_(std::move(a)), b_(std::move(b)) {
    b_->skip_to(b_start);
  }
  std::optional<SourceScan> next() override {
    if (auto s = a_->next()) {
      s->replay = true;
      return s;
    }
    return b_->next();
  }
  void skip_to(std::size_t) override {
    throw InvalidArgument("a resumed (chained) source cannot be skipped again");
  }
  std::size_t size() const override { return b_->size(); }
  std::string describe() const override { return fmt::format("{}, then {}", a_->describe(), b_->describe()); }
  bool live() const override { return b_->live(); }

 private:
  std::unique_ptr<ScanSource> a_, b_;
};

}  // namespace

std::unique_ptr<ScanSource> make_simulated_source(const SimulationParams& params, std::uint64_t seed,
                                                  std::size_t max_scans) {
  return std::make_unique<SimulatedSource>(params, seed, max_scans, false);
}
std::unique_ptr<ScanSource> make_simulated_raw_source(const SimulationParams& params, std::uint64_t seed,
                                                      std::size_t max_scans) {
  return std::make_unique<SimulatedSource>(params, seed, max_scans, true);
}
std::unique_ptr<ScanSource> make_raw_log_source(const std::filesystem::path& log, std::size_t max_scans) {
  return std::make_unique<RawLogSource>(log, max_scans);
}
std::unique_ptr<ScanSource> make_dump_source(const std::filesystem::path& dump, std::size_t max_scans) {
  DumpContents c = read_dump(dump);
  c.scans.resize(limit(c.scans.size(), max_scans));
  return std::make_unique<MemorySource>(std::move(c.scans), fmt::format("dump {}", c.file.string()));
}
std::unique_ptr<ScanSource> make_memory_source(std::vector<DumpScan> scans, std::string name) {
  return std::make_unique<MemorySource>(std::move(scans), std::move(name));
}
std::unique_ptr<ScanSource> make_directory_source(const std::filesystem::path& dir, std::size_t max_scans) {
  return std::make_unique<DirectorySource>(dir, max_scans);
}
std::unique_ptr<ScanSource> make_chained_source(std::unique_ptr<ScanSource> first, std::unique_ptr<ScanSource> second,
                                                std::size_t second_start) {
  return std::make_unique<ChainedSource>(std::move(first), std::move(second), second_start);
}

}  // namespace rescuemap::server
