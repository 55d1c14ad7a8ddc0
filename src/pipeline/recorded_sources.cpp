// Sources over recordings: dumps (io/dump.hpp), raw 2D logs (io/raw_log.hpp),
// scans in memory (resume), and the chain of a resumed run.

#include <algorithm>
#include <memory>
#include <utility>

#include <fmt/core.h>

#include "rescuemap/core/error.hpp"
#include "rescuemap/io/raw_log.hpp"
#include "rescuemap/pipeline/sources.hpp"
#include "rescuemap/sensor/assembly.hpp"
#include "rescuemap/sensor/raw_stop.hpp"

namespace rescuemap::pipeline {

namespace {

class MemorySource final : public ScanSource {
 public:
  MemorySource(std::vector<DumpScan> scans, std::string name, std::string kind, bool paced_by_stamps)
      : scans_(std::move(scans)), name_(std::move(name)), kind_(std::move(kind)), paced_by_stamps_(paced_by_stamps) {}
  bool paced_by_stamps() const override { return paced_by_stamps_; }
  std::optional<SourceScan> next() override {
    if (next_ >= scans_.size()) return std::nullopt;
    DumpScan& d = scans_[next_];
    SourceScan s;
    s.source_index = static_cast<std::size_t>(std::max(d.index, 0));
    s.number = d.index;
    s.name = scan_name(d.index);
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
  std::string kind() const override { return kind_; }

 private:
  std::vector<DumpScan> scans_;
  std::string name_, kind_;
  bool paced_by_stamps_ = false;
  std::size_t next_ = 0;
};

class RawLogSource final : public ScanSource {
 public:
  RawLogSource(const std::filesystem::path& log, const SourceOptions& o) : log_(log) {
    for (RawStop& s : read_raw_log(log))
      if (!((o.start >= 0 && s.index < o.start) || (o.end >= 0 && s.index > o.end))) stops_.push_back(std::move(s));
    if (o.max_scans > 0 && stops_.size() > o.max_scans) stops_.resize(o.max_scans);
  }
  std::optional<SourceScan> next() override {
    if (next_ >= stops_.size()) return std::nullopt;
    const RawStop& stop = stops_[next_];
    SourceScan s;
    s.source_index = next_;
    s.number = stop.index;
    s.name = scan_name(stop.index);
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
  std::string kind() const override { return "raw-log"; }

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
  std::string kind() const override { return b_->kind(); }
  bool live() const override { return b_->live(); }
  bool paced_by_stamps() const override { return b_->paced_by_stamps(); }
  Eigen::Vector3d origin() const override { return b_->origin(); }
  const BagScanSet* bag() const override { return b_->bag(); }

 private:
  std::unique_ptr<ScanSource> a_, b_;
};

}  // namespace

namespace detail {

std::unique_ptr<ScanSource> open_dump_source(const std::filesystem::path& dump, const SourceOptions& o) {
  DumpContents c = read_dump(dump);
  std::vector<DumpScan> keep;
  for (DumpScan& s : c.scans)
    if (!((o.start >= 0 && s.index < o.start) || (o.end >= 0 && s.index > o.end))) keep.push_back(std::move(s));
  if (o.max_scans > 0 && keep.size() > o.max_scans) keep.resize(o.max_scans);
  return std::make_unique<MemorySource>(std::move(keep), fmt::format("dump {}", c.file.string()), "dump", false);
}

std::unique_ptr<ScanSource> open_raw_log_source(const std::filesystem::path& log, const SourceOptions& o) {
  return std::make_unique<RawLogSource>(log, o);
}

}  // namespace detail

std::unique_ptr<ScanSource> make_memory_source(std::vector<DumpScan> scans, std::string name, bool paced_by_stamps) {
  return std::make_unique<MemorySource>(std::move(scans), std::move(name), "dump", paced_by_stamps);
}

std::unique_ptr<ScanSource> make_chained_source(std::unique_ptr<ScanSource> first, std::unique_ptr<ScanSource> second,
                                                std::size_t second_start) {
  return std::make_unique<ChainedSource>(std::move(first), std::move(second), second_start);
}

}  // namespace rescuemap::pipeline
