#pragma once
// A mapping session: scan source -> Mapper -> sinks, the one loop behind `map`
// (as fast as possible) and `serve` (paced like the robot, with the live map as
// an observer), docs/architecture.md. Stages run on their own threads, joined by
// small bounded queues, in the spirit of Robbie's modules and messages
// (SYSTEM.md §7):
//
//   source --[scans, cap N]--> mapper --(observers: live map, progress)
//                                   \--[dump items, cap N]--> dump writer
//                                    \-- at the end: final map writer (map.ply, trajectory.tum)
//
// Observers run on the mapper's thread and must be quick (serve's LiveMap has
// short critical sections and copies nothing large, so a slow or stalled viewer
// never slows mapping down). The dump writer may apply back pressure (a dump
// must be complete), clients may not.
//
// Resume: with a dump sink, a dump left in the directory by an earlier run
// (killed or finished) is read first; its scans are mapped again at once (not
// paced) and rewritten to the new dump, then the source continues after the last
// recovered scan. The old file is kept as dump.rmd.resume until every recovered
// scan is in the new dump, so a kill during the resume loses nothing either.

#include <atomic>
#include <exception>
#include <chrono>
#include <condition_variable>
#include <cstddef>
#include <filesystem>
#include <functional>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "rescuemap/pipeline/map_builder.hpp"
#include "rescuemap/pipeline/scan_source.hpp"
#include "rescuemap/pipeline/session_observer.hpp"

namespace rescuemap::pipeline {

// The clock that paces a live source (SessionParams::scan_period_s) or a
// recording by its stamps (SessionParams::stamp_speedup). The
// steady clock by default; tests inject a manual one, so that pacing and a stop
// during a wait are checked on simulated time instead of sleeps.
class PaceClock {
 public:
  using time_point = std::chrono::steady_clock::time_point;
  virtual ~PaceClock() = default;
  virtual time_point now() const = 0;
  // Blocks (lock held on entry and on return) until `deadline` on this clock
  // or until stopped() holds; request_stop() notifies `cv`.
  virtual void wait_until(std::unique_lock<std::mutex>& lock, std::condition_variable& cv, time_point deadline,
                          const std::function<bool()>& stopped) = 0;
};

struct SessionParams {
  std::size_t queue_capacity = 2;   // scans waiting between stages [1, 64]
  double scan_period_s = 0.0;       // pace of a live source: seconds between scans; 0 = as fast as possible [0, 3600]
  // Pace of a recording by its own clock (a source with paced_by_stamps()): scan k
  // is handed to the mapper (stamp_k - stamp_0) / stamp_speedup after the first
  // live scan, on `clock`; 1 = the recording's real pace, N = N times faster,
  // 0 = off (scan_period_s applies). A source without stamps of its own is refused
  // rather than paced some other way. Wins over scan_period_s. [0, 1e6]
  double stamp_speedup = 0.0;
  std::filesystem::path dump_dir;   // dump sink (io/dump.hpp); empty = off
  bool resume = true;               // continue from a dump found in dump_dir
  std::filesystem::path map_dir;    // final map writer: map.ply + trajectory.tum at the end; empty = off
  std::string config_yaml;          // recorded in the dump's config record
  std::shared_ptr<PaceClock> clock; // paces the live source; null = the steady clock
  std::vector<SessionObserver*> observers;  // not owned; must outlive the session
  void validate() const;
};

struct SessionResult {
  std::size_t scans = 0;          // mapped in this run (resumed ones included)
  std::size_t resumed = 0;        // recovered from an earlier run's dump
  std::size_t rejected = 0;
  bool stopped = false;           // ended by request_stop() before the source ran out
  double wall_s = 0.0;            // start() to the end of the sinks
  double mapping_s = 0.0;         // time inside add_scan + finish (mapper throughput)
  std::vector<std::filesystem::path> files;  // written by the sinks
  std::vector<std::string> names;            // the source's name of each mapped scan, in mapper order
  std::string error;              // a stage failed (the message); empty when all went well
  // The failure itself, so a front end can rethrow it and exit with its kind's code
  // (ParseError / InvalidArgument: bad input, 2; IoError: 1). A mapper error names the
  // scan ("scan 12 (scan012): ...").
  std::exception_ptr exception;
};

class MappingSession {
 public:
  // Throws InvalidArgument for bad params, and IoError/ParseError if a dump to
  // resume from cannot be read.
  MappingSession(std::unique_ptr<ScanSource> source, std::unique_ptr<MapBuilder> builder, SessionParams params);
  ~MappingSession();  // request_stop() + wait()
  MappingSession(const MappingSession&) = delete;
  MappingSession& operator=(const MappingSession&) = delete;

  void start();
  // Ctrl-C / SIGTERM: no new scans; the scan being mapped is finished, the dump
  // and the final map are written completely. Safe to call from any thread, twice.
  void request_stop();
  bool finished() const;
  // Joins every stage (once); returns the same result on later calls.
  const SessionResult& wait();
  // start() + wait(), then rethrows a stage's failure: the synchronous form (`map`).
  const SessionResult& run();

  std::size_t resumed() const { return resumed_; }
  const std::string& source_description() const { return source_description_; }

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
  std::size_t resumed_ = 0;
  std::string source_description_;
};

}  // namespace rescuemap::pipeline
