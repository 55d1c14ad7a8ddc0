#include "rescuemap/pipeline/mapping_session.hpp"

#include <algorithm>
#include <chrono>
#include <optional>
#include <utility>

#include <fmt/core.h>

#include "rescuemap/core/error.hpp"
#include "rescuemap/io/cloud_io.hpp"
#include "rescuemap/io/dump.hpp"
#include "rescuemap/io/trajectory_io.hpp"
#include "rescuemap/pipeline/bounded_queue.hpp"
#include "rescuemap/pipeline/origin_shift.hpp"
#include "rescuemap/pipeline/sources.hpp"

namespace rescuemap::pipeline {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

void SessionParams::validate() const {
  require_in_range("queue_capacity", static_cast<double>(queue_capacity), 1, 64);
  require_in_range("scan_period_s", scan_period_s, 0.0, 3600.0);
  require_in_range("stamp_speedup", stamp_speedup, 0.0, 1e6);
  for (const SessionObserver* o : observers)
    if (!o) throw InvalidArgument("SessionParams::observers: null observer");
}

namespace {

constexpr const char* kResumeName = "dump.rmd.resume";

// Plain members, not std::optional: GCC 12 reports false -Wuninitialized on
// moving optionals of vectors through the queue.
struct DumpItem {
  bool has_scan = false;
  DumpScan scan;
  bool has_poses = false;
  DumpPoses poses;
};

bool same(const Transform& a, const Transform& b) { return (a.matrix() - b.matrix()).cwiseAbs().maxCoeff() == 0.0; }

// The best dump left by an earlier run: the readable candidate with most scans.
struct Recovered {
  fs::path file;
  std::vector<DumpScan> scans;
};
std::optional<Recovered> find_dump_to_resume(const fs::path& dir) {
  std::optional<Recovered> best;
  for (const char* name : {"dump.rmd", "dump.rmd.part", kResumeName}) {
    const fs::path f = dir / name;
    std::error_code ec;
    if (!fs::is_regular_file(f, ec)) continue;
    try {
      DumpContents c = read_dump(f);
      if (!best || c.scans.size() > best->scans.size()) best = Recovered{f, std::move(c.scans)};
    } catch (const std::exception& e) {
      fmt::print(stderr, "warning: cannot resume from {}: {}\n", f.string(), e.what());
    }
  }
  if (best && best->scans.empty()) return std::nullopt;
  return best;
}

class SteadyPaceClock final : public PaceClock {
 public:
  time_point now() const override { return Clock::now(); }
  void wait_until(std::unique_lock<std::mutex>& lock, std::condition_variable& cv, time_point deadline,
                  const std::function<bool()>& stopped) override {
    cv.wait_until(lock, deadline, stopped);
  }
};

}  // namespace

struct MappingSession::Impl {
  std::unique_ptr<ScanSource> source;
  std::unique_ptr<MapBuilder> builder;
  SessionParams params;
  std::size_t resumed = 0;
  fs::path resume_file;  // dump.rmd.resume while recovered scans are not all rewritten

  BoundedQueue<SourceScan> scans;
  BoundedQueue<DumpItem> dump_items;
  std::atomic<bool> stop{false};
  std::atomic<bool> done{false};
  std::mutex pace_mutex;
  std::condition_variable pace_cv;
  std::thread source_thread, mapper_thread, dump_thread;
  bool started = false, joined = false;
  SessionResult result;
  std::mutex error_mutex;
  Clock::time_point t0;

  Impl(std::size_t cap) : scans(cap), dump_items(cap) {}

  void fail(const std::string& what, std::exception_ptr e) {
    std::lock_guard lock(error_mutex);
    if (result.error.empty()) {
      result.error = what;
      result.exception = std::move(e);
    }
    stop = true;
    pace_cv.notify_all();
    scans.close();
  }

  void add_file(const fs::path& f) {
    std::lock_guard lock(error_mutex);
    result.files.push_back(f);
  }

  void run_source() {
    try {
      PaceClock& clock = *params.clock;
      auto next_time = clock.now();
      const auto period = std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(params.scan_period_s));
      const bool by_stamps = params.stamp_speedup > 0.0;
      bool first_live = true;
      PaceClock::time_point t_first{};
      double stamp_first = 0.0;
      while (!stop) {
        std::optional<SourceScan> s = source->next();
        if (!s) break;
        if (!s->replay && (by_stamps || params.scan_period_s > 0.0)) {
          // Real pace: one scan per period on the wall clock (the time the
          // simulation itself took counts), interruptible by request_stop().
          // A recording: scan k at (stamp_k - stamp_0) / speed-up after the first
          // live scan, so time spent reading or mapping does not add up over the
          // run (a stamp that goes back is handed at once).
          if (first_live) {
            next_time = t_first = clock.now();
            stamp_first = s->input.stamp;
            first_live = false;
          } else if (by_stamps) {
            next_time = t_first + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(
                                      (s->input.stamp - stamp_first) / params.stamp_speedup));
          }
          std::unique_lock lock(pace_mutex);
          clock.wait_until(lock, pace_cv, next_time, [&] { return stop.load(); });
          if (!by_stamps) next_time += period;
        }
        if (stop || !scans.push(std::move(*s))) break;
      }
    } catch (const std::exception& e) {
      fail(fmt::format("source: {}", e.what()), std::current_exception());
    }
    scans.close();
  }

  // Publishes (and returns for the dump) the poses that changed since last time.
  void publish_poses(std::vector<Transform>& last_poses, DumpItem* dump, bool include_newest) {
    const std::size_t n = builder->num_scans();
    std::vector<std::pair<std::size_t, Transform>> changed;
    std::vector<std::pair<int, Transform>> for_dump;
    last_poses.resize(n, Transform(Eigen::Matrix4d::Zero()));
    for (std::size_t i = 0; i < n; ++i) {
      const Transform T = builder->pose(static_cast<int>(i));
      const bool is_newest = i + 1 == n && include_newest;
      if (!is_newest && same(T, last_poses[i])) continue;
      if (!is_newest) changed.emplace_back(i, T);
      for_dump.emplace_back(static_cast<int>(i), T);
      last_poses[i] = T;
    }
    if (!changed.empty())
      for (SessionObserver* o : params.observers) o->on_poses(builder->pose_version(), changed);
    if (dump && !for_dump.empty()) {
      dump->has_poses = true;
      dump->poses = DumpPoses{builder->pose_version(), std::move(for_dump)};
    }
  }

  // The mapper names neither file nor scan in its errors; the source does.
  const ScanReport& add_scan_naming_it(SourceScan& s) {
    try {
      return builder->add_scan(std::move(s.input));
    } catch (const InvalidArgument& e) {
      throw InvalidArgument(fmt::format("scan {} ({}): {}", s.source_index, s.name, e.what()));
    }
  }

  void run_mapper() {
    std::vector<Transform> last_poses;  // as last published / dumped
    std::uint64_t pose_version = builder->pose_version();
    const bool dumping = !params.dump_dir.empty();
    const bool paced = params.stamp_speedup > 0.0 || params.scan_period_s > 0.0;
    try {
      for (;;) {
        std::optional<SourceScan> s = scans.pop();
        // A stop request drops the scans still queued (not started): a resumed
        // run takes them from the source again.
        if (!s || stop) break;
        DumpItem item;
        if (dumping) {
          item.has_scan = true;
          item.scan = DumpScan{static_cast<int>(s->source_index), s->input.stamp, s->input.T_odom_scan, s->input.cloud};
        }
        const auto a = Clock::now();
        result.names.push_back(s->name);
        const ScanReport& r = add_scan_naming_it(*s);
        result.mapping_s += std::chrono::duration<double>(Clock::now() - a).count();
        ++result.scans;
        if (!r.accepted) ++result.rejected;
        for (SessionObserver* o : params.observers) o->on_scan(r, builder->scan_cloud(r.index), builder->pose(r.index));
        last_poses.resize(builder->num_scans(), Transform(Eigen::Matrix4d::Zero()));
        last_poses[static_cast<std::size_t>(r.index)] = builder->pose(r.index);
        // A paced run (a live robot, a recording at its pace) with no scan waiting: what
        // the mapper holds for the next scan (a loop closure found beside it) is applied
        // now rather than when the next scan comes, seconds later for a stop-and-go
        // scanner. Only here: an unpaced run keeps the mapper's fixed order, so its
        // result does not depend on how fast the source reads.
        if (paced && scans.size() == 0) builder->settle();
        if (builder->pose_version() != pose_version) {
          pose_version = builder->pose_version();
          publish_poses(last_poses, dumping ? &item : nullptr, false);
        }
        if (dumping) {
          // The new scan's pose goes into the dump's pose record too.
          if (!item.has_poses) item.poses = DumpPoses{pose_version, {}};
          item.has_poses = true;
          item.poses.poses.emplace_back(r.index, builder->pose(r.index));
          if (!dump_items.push(std::move(item))) throw std::runtime_error("dump writer stopped");
        }
      }
      result.stopped = stop.load();
      const auto a = Clock::now();
      builder->finish();
      result.mapping_s += std::chrono::duration<double>(Clock::now() - a).count();
      {
        // finish() may move scans (pairwise-iterated refines the chain here).
        DumpItem item;
        publish_poses(last_poses, dumping ? &item : nullptr, false);
        if (dumping && item.has_poses) dump_items.push(std::move(item));
      }
      write_final_map();
    } catch (const std::exception& e) {
      fail(fmt::format("mapper: {}", e.what()), std::current_exception());
    }
    dump_items.close();
  }

  void write_final_map() {
    if (params.map_dir.empty()) return;
    fs::create_directories(params.map_dir);
    // Georeferenced input: the map and the poses go back to the file's frame (origin_shift.hpp).
    const Eigen::Vector3d origin = source->origin();
    PreciseCloud map;
    map.origin = origin;
    const auto pts = builder->map_points();
    map.cloud.points.assign(pts.begin(), pts.end());
    // Temp name keeps the extension (the writer picks the format from it), then rename.
    const fs::path ply = params.map_dir / "map.ply", ply_tmp = params.map_dir / "map.tmp.ply";
    write_cloud(ply_tmp, map);
    fs::rename(ply_tmp, ply);
    Trajectory t;
    for (std::size_t i = 0; i < builder->num_scans(); ++i) {
      t.stamps.push_back(builder->stamp(static_cast<int>(i)));  // the input's clock (a bag's), else the index
      t.poses.push_back(shift_pose_out_of_origin(builder->pose(static_cast<int>(i)), origin));
    }
    const fs::path tum = params.map_dir / "trajectory.tum", tum_tmp = params.map_dir / "trajectory.tmp.tum";
    write_tum(tum_tmp, t);
    fs::rename(tum_tmp, tum);
    add_file(ply);
    add_file(tum);
  }

  void run_dump() {
    try {
      DumpWriter writer(params.dump_dir, params.config_yaml);
      std::size_t written = 0;
      while (std::optional<DumpItem> item = dump_items.pop()) {
        if (item->has_scan) {
          writer.write_scan(item->scan);
          ++written;
        }
        if (item->has_poses) writer.write_poses(item->poses);
        if (!resume_file.empty() && written >= resumed) {
          // Every recovered scan is in the new dump: the old file can go.
          fs::remove(resume_file);
          resume_file.clear();
        }
      }
      writer.close();
      add_file(params.dump_dir / "dump.rmd");
    } catch (const std::exception& e) {
      fail(fmt::format("dump writer: {}", e.what()), std::current_exception());
      // Unblock the mapper if it waits on a full queue.
      while (dump_items.pop()) {
      }
    }
  }
};

MappingSession::MappingSession(std::unique_ptr<ScanSource> source, std::unique_ptr<MapBuilder> builder,
                               SessionParams params) {
  params.validate();
  if (!source || !builder) throw InvalidArgument("MappingSession: source and mapper are required");
  if (params.stamp_speedup > 0.0 && !source->paced_by_stamps())
    throw InvalidArgument(fmt::format("MappingSession: stamp_speedup = {} needs a recording with its own clock; {} has none",
                                      params.stamp_speedup, source->describe()));
  impl_ = std::make_unique<Impl>(params.queue_capacity);
  impl_->params = std::move(params);
  if (!impl_->params.clock) impl_->params.clock = std::make_shared<SteadyPaceClock>();
  impl_->builder = std::move(builder);
  const fs::path& dir = impl_->params.dump_dir;
  if (!dir.empty() && impl_->params.resume) {
    if (std::optional<Recovered> rec = find_dump_to_resume(dir)) {
      resumed_ = rec->scans.size();
      const std::size_t next = static_cast<std::size_t>(std::max(rec->scans.back().index, 0)) + 1;
      // Keep the recovered file under its own name until it is rewritten.
      const fs::path keep = dir / kResumeName;
      if (rec->file != keep) fs::rename(rec->file, keep);
      for (const char* other : {"dump.rmd", "dump.rmd.part"}) fs::remove(dir / other);
      impl_->resume_file = keep;
      source = make_chained_source(make_memory_source(std::move(rec->scans), fmt::format("resumed dump {}", keep.string())),
                                   std::move(source), next);
    }
  }
  impl_->resumed = resumed_;
  impl_->result.resumed = resumed_;
  source_description_ = source->describe();
  impl_->source = std::move(source);
  for (SessionObserver* o : impl_->params.observers) o->on_start(impl_->builder->strategy(), impl_->source->size());
}

MappingSession::~MappingSession() {
  if (impl_ && impl_->started) {
    request_stop();
    wait();
  }
}

void MappingSession::start() {
  if (impl_->started) return;
  impl_->started = true;
  impl_->t0 = Clock::now();
  Impl* p = impl_.get();
  if (!p->params.dump_dir.empty()) p->dump_thread = std::thread([p] { p->run_dump(); });
  p->mapper_thread = std::thread([p] {
    p->run_mapper();
    for (SessionObserver* o : p->params.observers) o->on_finish();
    p->done = true;
  });
  p->source_thread = std::thread([p] { p->run_source(); });
}

void MappingSession::request_stop() {
  impl_->stop = true;
  impl_->pace_cv.notify_all();
  impl_->scans.close();
}

bool MappingSession::finished() const { return impl_->done.load(); }

const SessionResult& MappingSession::wait() {
  Impl& p = *impl_;
  if (!p.started || p.joined) return p.result;
  if (p.source_thread.joinable()) p.source_thread.join();
  if (p.mapper_thread.joinable()) p.mapper_thread.join();
  if (p.dump_thread.joinable()) p.dump_thread.join();
  p.joined = true;
  p.result.wall_s = std::chrono::duration<double>(Clock::now() - p.t0).count();
  return p.result;
}

const SessionResult& MappingSession::run() {
  start();
  const SessionResult& r = wait();
  if (r.exception) std::rethrow_exception(r.exception);
  return r;
}

}  // namespace rescuemap::pipeline
