#pragma once
// The state the live map server publishes, and its event log.
//
// One writer (the mapper stage) appends scans, pose corrections and status; any
// number of readers (HTTP handlers, SSE streams) take consistent snapshots or
// read the event log from a sequence number on. Every mutation is one short
// critical section that copies nothing large, so the mapper never waits on a
// client: readers copy shared pointers out under the lock and format/send them
// afterwards (docs/server.md, "Mapping never waits on a client").
//
// Event log (the SSE channel of docs/api.md): every event gets the next
// sequence number, strictly increasing from 1. A reconnecting client replays
// every event after the last id it saw. To keep the log O(scans) instead of
// O(scans^2) (a loop closure may move every earlier scan), an event whose whole
// effect is overwritten by a later one is *superseded*: a status event by the next
// status event, a poses event by a later poses event that covers all of its scan
// indices. Replaying without them leaves a client in exactly the same state, so
// nothing is missing and nothing is duplicated; ids stay strictly increasing but
// may have gaps.

#include <chrono>
#include <condition_variable>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "rescuemap/core/point_cloud.hpp"
#include "rescuemap/core/transform.hpp"

namespace rescuemap::server {

struct LiveMapParams {
  // Status events are coalesced to at most one per interval (seconds, [0.01, 60]).
  double status_interval_s = 0.25;
  void validate() const;
};

// The per-scan figures the server publishes (a copy of the mapper's ScanReport
// without the pose, which lives in LiveMap and may change later).
struct PublishedScan {
  std::size_t index = 0;
  bool accepted = true;
  std::string reason;  // why a scan was rejected; empty when accepted
  int iterations = 0;
  double rmse = 0.0;          // metres
  double inlier_ratio = 0.0;  // share of points with a correspondence, [0, 1]
  double time_ms = 0.0;       // registration time of this scan
};

enum class EventType { kScan, kPoses, kStatus, kDone };
const char* event_name(EventType type);

struct MapEvent {
  std::uint64_t seq = 0;
  EventType type = EventType::kStatus;
  std::shared_ptr<const std::string> data;  // the SSE data: JSON, one line
};

// Little-endian float32 x y z triplets in the scan's own frame.
struct PointBuffer {
  std::size_t count = 0;
  std::string bytes;
};

// Every scan as it is now, for consumers that derive a layer from the whole map (the
// terrain of GET /api/terrain): the points are shared, not copied.
struct MapSnapshot {
  struct Scan {
    std::size_t index = 0;
    bool accepted = true;
    std::shared_ptr<const std::string> xyz;  // little-endian float32 triplets, the scan's own frame
    std::size_t count = 0;
    Transform pose = Transform::Identity();  // T_map_scan
  };
  std::uint64_t seq = 0;
  std::uint64_t pose_version = 0;
  std::vector<Scan> scans;  // by arrival
};

// Result of reading the log: the events, plus whether the map is finished and
// every event has been handed out (a stream may then idle with heartbeats).
struct EventBatch {
  std::vector<MapEvent> events;
  std::uint64_t last_seq = 0;  // newest sequence number in the log when read
  bool closed = false;         // LiveMap::close() was called (server shutting down)
};

class LiveMap {
 public:
  explicit LiveMap(LiveMapParams params = {});
  LiveMap(const LiveMap&) = delete;
  LiveMap& operator=(const LiveMap&) = delete;

  // --- writer side (one thread: the mapper stage) -------------------------------
  void set_strategy(std::string name);
  // A new scan is in the map: appends a `scan` event; returns its sequence number.
  // Throws InvalidArgument if report.index was published already.
  std::uint64_t add_scan(const PublishedScan& report, const PointCloud& cloud_own_frame,
                         const Transform& T_map_scan);
  // Earlier scans' poses changed: appends one `poses` event with the given poses
  // (unknown indices throw InvalidArgument). Returns its sequence number, or 0 if
  // nothing changed (no event).
  std::uint64_t update_poses(std::uint64_t pose_version,
                             const std::vector<std::pair<std::size_t, Transform>>& poses);
  // Appends a `status` event if the figures changed since the last one and at
  // least status_interval_s has passed (force: regardless of the interval).
  void tick(bool force = false);
  // Mapping finished: a final status event, then `done`. Idempotent.
  void finish();
  // Server shutdown: wakes every waiting reader; events_after returns closed.
  void close();

  // --- reader side (any thread) ----------------------------------------------------
  std::string status_json() const;      // GET /api/status
  std::string scans_json() const;       // GET /api/scans, consistent with its "seq"
  std::string trajectory_json() const;  // GET /api/trajectory
  MapSnapshot snapshot() const;         // one short critical section; points shared
  // Points of scan `index`, every `stride`-th (stride >= 1); nullopt if unknown.
  std::optional<PointBuffer> points(std::size_t index, std::size_t stride = 1) const;
  // Live events with seq > since (oldest first, at most max_events), waiting up
  // to `wait` for the first one to appear.
  EventBatch events_after(std::uint64_t since, std::size_t max_events,
                          std::chrono::milliseconds wait) const;

  std::uint64_t seq() const;
  std::uint64_t pose_version() const;
  std::size_t num_scans() const;
  std::size_t num_points() const;  // points of the accepted scans
  bool done() const;
  std::size_t live_events() const;  // events not superseded (memory check in tests)

 private:
  struct Scan {
    PublishedScan report;
    std::shared_ptr<const std::string> xyz;  // little-endian float32 triplets
    std::size_t count = 0;
    Transform pose = Transform::Identity();
  };
  struct Entry {
    MapEvent event;
    std::vector<std::size_t> pose_indices;  // kPoses: sorted scan indices it sets
  };

  std::uint64_t append_locked(EventType type, std::string data, std::vector<std::size_t> pose_indices = {});
  void status_locked();
  std::string status_event_json_locked() const;

  LiveMapParams params_;
  mutable std::mutex mutex_;
  mutable std::condition_variable changed_;
  std::string strategy_ = "unknown";
  std::vector<Scan> scans_;          // by arrival; scans_by_index_ maps index -> slot
  std::vector<std::ptrdiff_t> slot_;  // scan index -> position in scans_, -1 if none
  std::vector<Entry> log_;            // ordered by seq
  std::uint64_t seq_ = 0;
  std::uint64_t pose_version_ = 0;
  std::size_t points_ = 0, rejected_ = 0;
  double total_ms_ = 0.0, last_ms_ = 0.0;
  bool status_dirty_ = false, done_ = false, closed_ = false;
  std::chrono::steady_clock::time_point last_status_{};
};

}  // namespace rescuemap::server
