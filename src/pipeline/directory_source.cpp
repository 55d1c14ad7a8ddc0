// Directories of scans with the one pose rule (pipeline/sources.hpp): 3DTK
// directories, numbered or time-stamped clouds with a trajectory, and the
// Stanford bun.conf, whose order and names define the sequence.

#include <cmath>
#include <memory>
#include <optional>
#include <utility>

#include <fmt/core.h>

#include "detail/cloud_loader.hpp"
#include "rescuemap/core/error.hpp"
#include "rescuemap/io/pose_io.hpp"
#include "rescuemap/io/scan_directory.hpp"
#include "rescuemap/io/trajectory_io.hpp"
#include "rescuemap/pipeline/origin_shift.hpp"
#include "rescuemap/pipeline/sources.hpp"

namespace rescuemap::pipeline {

namespace {

namespace fs = std::filesystem;

class CloudListSource final : public ScanSource {
 public:
  CloudListSource(std::vector<DirectoryScan> scans, std::string kind, std::string what, const ScanLoadOptions& load)
      : scans_(std::move(scans)), kind_(std::move(kind)), what_(std::move(what)), loader_(load) {}
  std::optional<SourceScan> next() override {
    if (next_ >= scans_.size()) return std::nullopt;
    const DirectoryScan& p = scans_[next_];
    SourceScan s;
    s.source_index = next_;
    s.number = p.number;
    s.name = p.name;
    s.input.cloud = loader_.load(p.cloud);
    s.input.T_odom_scan = shift_pose_into_origin(p.T_odom_scan, loader_.origin());
    s.input.stamp = p.stamp;
    ++next_;
    return s;
  }
  void skip_to(std::size_t index) override { next_ = index; }
  std::size_t size() const override { return scans_.size(); }
  std::string describe() const override { return fmt::format("{} ({} scans)", what_, scans_.size()); }
  std::string kind() const override { return kind_; }
  Eigen::Vector3d origin() const override { return loader_.origin(); }

 private:
  std::vector<DirectoryScan> scans_;
  std::string kind_, what_;
  detail::CloudLoader loader_;
  std::size_t next_ = 0;
};

bool selected(int k, const SourceOptions& o) { return !((o.start >= 0 && k < o.start) || (o.end >= 0 && k > o.end)); }

// bun.conf: the sequence is the file's order; clouds found by name beside it.
std::vector<DirectoryScan> bun_conf_plan(const fs::path& dir, const Trajectory& traj, const SourceOptions& o) {
  std::vector<DirectoryScan> plan;
  for (std::size_t k = 0; k < traj.size(); ++k) {
    if (!selected(static_cast<int>(k), o)) continue;
    fs::path f = dir / traj.names[k];
    if (f.extension().empty()) f += ".ply";  // bun.conf names with or without the extension
    if (!fs::exists(f))
      throw ParseError(o.poses.string(), ParseError::Where::kNone, 0,
                       "names a scan that is not in " + dir.string() + ": " + f.filename().string());
    plan.push_back({f, static_cast<int>(k), fs::path(traj.names[k]).stem().string(),
                    o.ignore_poses ? Transform::Identity() : traj.poses[k], static_cast<double>(k),
                    o.ignore_poses ? fs::path() : o.poses});
  }
  if (o.max_scans > 0 && plan.size() > o.max_scans) plan.resize(o.max_scans);
  return plan;
}

// Rule 1 of sources.hpp for a TUM/KITTI trajectory: by stamp = scan number when every scan
// has one, else by stamp = the time in a time-stamped name, else by order when the counts
// agree; anything else is an error (a guess would pair scans with the wrong poses silently).
std::vector<std::size_t> trajectory_rows(const Trajectory& traj, const std::vector<ScanEntry>& entries,
                                         const fs::path& file) {
  auto match = [&](auto&& stamp_of, double tol) {
    std::vector<std::size_t> rows;
    for (const ScanEntry& e : entries) {
      const double want = stamp_of(e);
      std::size_t k = 0;
      while (k < traj.size() && !(std::abs(traj.stamps[k] - want) <= tol)) ++k;
      if (k == traj.size()) return std::vector<std::size_t>{};
      rows.push_back(k);
    }
    return rows;
  };
  std::vector<std::size_t> rows = match([](const ScanEntry& e) { return static_cast<double>(e.number); }, 0.0);
  if (!entries.empty() && rows.size() == entries.size()) return rows;
  // TUM stamps are written to the microsecond or coarser: 1 ms tells neighbouring scans apart.
  rows = match([](const ScanEntry& e) { return e.stamp_s; }, 1e-3);
  if (!entries.empty() && rows.size() == entries.size()) return rows;
  if (traj.size() == entries.size()) {
    for (std::size_t i = 0; i < entries.size(); ++i) rows.push_back(i);
    return rows;
  }
  throw ParseError(file.string(), ParseError::Where::kNone, 0,
                   fmt::format("cannot pair its {} poses with the {} selected scans: the stamps are neither the scan "
                               "numbers ({} ...) nor the times in the file names, and the counts differ",
                               traj.size(), entries.size(), entries.empty() ? 0 : entries.front().number));
}

// The pose file rule 2 picks (empty: none beside the cloud).
const fs::path& pose_file_of(const ScanEntry& e, PoseRule rule) {
  const fs::path& first = rule == PoseRule::kOdometry ? e.pose : e.frames;
  const fs::path& second = rule == PoseRule::kOdometry ? e.frames : e.pose;
  return !first.empty() ? first : second;
}

std::optional<Trajectory> trajectory_of(const SourceOptions& o) {
  std::optional<Trajectory> traj = o.trajectory;
  if (!traj && !o.poses.empty()) traj = read_trajectory(o.poses);
  return traj;
}

bool is_bun_conf(const std::optional<Trajectory>& traj) { return traj && !traj->names.empty(); }

}  // namespace

std::vector<DirectoryScan> list_directory_scans(const fs::path& dir, const SourceOptions& o) {
  const std::optional<Trajectory> traj = trajectory_of(o);
  if (is_bun_conf(traj)) return bun_conf_plan(dir, *traj, o);

  std::vector<ScanEntry> entries = list_scan_directory(dir, o.start, o.end);
  if (o.max_scans > 0 && entries.size() > o.max_scans) entries.resize(o.max_scans);
  std::vector<std::size_t> rows;
  if (traj && !o.ignore_poses) rows = trajectory_rows(*traj, entries, o.poses);
  std::vector<DirectoryScan> plan;
  for (std::size_t i = 0; i < entries.size(); ++i) {
    const ScanEntry& e = entries[i];
    DirectoryScan p{e.cloud, e.number, scan_name(e.number), Transform::Identity(), static_cast<double>(e.number), {}};
    // A time-stamped name keeps its time; an index is the stamp otherwise.
    if (std::isfinite(e.stamp_s)) p.stamp = e.stamp_s;
    if (o.ignore_poses) {
    } else if (traj) {
      p.T_odom_scan = traj->poses[rows[i]];
      p.stamp = traj->stamps[rows[i]];
      p.pose_file = o.poses;
    } else {
      if (o.require_poses && e.pose.empty() && e.frames.empty())
        throw ParseError(e.cloud.string(), ParseError::Where::kNone, 0,
                         "has no .pose or .frames file beside it; give the trajectory with --poses");
      p.pose_file = pose_file_of(e, o.pose_rule);
      if (!p.pose_file.empty()) p.T_odom_scan = read_pose(p.pose_file);  // a .frames file: its last line
    }
    plan.push_back(std::move(p));
  }
  return plan;
}

namespace detail {

std::unique_ptr<ScanSource> open_directory_source(const fs::path& dir, const SourceOptions& o) {
  SourceOptions with_traj = o;
  with_traj.trajectory = trajectory_of(o);  // read once
  std::vector<DirectoryScan> plan = list_directory_scans(dir, with_traj);
  if (is_bun_conf(with_traj.trajectory))
    return std::make_unique<CloudListSource>(std::move(plan), "bun.conf",
                                             fmt::format("clouds of {} in {}", o.poses.string(), dir.string()), o.load);
  return std::make_unique<CloudListSource>(std::move(plan), with_traj.trajectory ? "clouds+trajectory" : "3dtk",
                                           fmt::format("scan directory {}", dir.string()), o.load);
}

}  // namespace detail

}  // namespace rescuemap::pipeline
