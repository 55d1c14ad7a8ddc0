#include "rescuemap/server/live_map.hpp"

#include <algorithm>
#include <bit>
#include <cstring>

#include <fmt/core.h>
#include <nlohmann/json.hpp>

#include "rescuemap/core/error.hpp"

namespace rescuemap::server {

static_assert(std::endian::native == std::endian::little,
              "point buffers are sent as the host's float32; add a byte swap for big-endian hosts");

using nlohmann::json;

void LiveMapParams::validate() const {
  require_in_range("status_interval_s", status_interval_s, 0.01, 60.0);
}

const char* event_name(EventType type) {
  switch (type) {
    case EventType::kScan: return "scan";
    case EventType::kPoses: return "poses";
    case EventType::kStatus: return "status";
    case EventType::kDone: return "done";
  }
  return "unknown";
}

namespace {

// Row-major 4x4 T_map_scan, as the API pins it.
json pose_json(const Transform& T) {
  json a = json::array();
  const Eigen::Matrix4d M = T.matrix();
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c) a.push_back(M(r, c));
  return a;
}

bool same_pose(const Transform& a, const Transform& b) {
  return (a.matrix() - b.matrix()).cwiseAbs().maxCoeff() == 0.0;
}

}  // namespace

LiveMap::LiveMap(LiveMapParams params) : params_(params) { params_.validate(); }

void LiveMap::set_strategy(std::string name) {
  std::lock_guard lock(mutex_);
  strategy_ = std::move(name);
}

std::uint64_t LiveMap::append_locked(EventType type, std::string data, std::vector<std::size_t> pose_indices) {
  Entry e;
  e.event.seq = ++seq_;
  e.event.type = type;
  e.event.data = std::make_shared<const std::string>(std::move(data));
  e.pose_indices = std::move(pose_indices);
  // Supersede earlier events whose effect this one overwrites completely.
  if (type == EventType::kStatus || type == EventType::kPoses) {
    for (auto it = log_.rbegin(); it != log_.rend(); ++it) {
      Entry& old = *it;
      if (old.event.type != type || !old.event.data) continue;
      if (type == EventType::kStatus) {
        old.event.data.reset();
        break;  // at most one live status event exists
      }
      if (std::includes(e.pose_indices.begin(), e.pose_indices.end(), old.pose_indices.begin(),
                        old.pose_indices.end())) {
        old.event.data.reset();
        old.pose_indices.clear();
        old.pose_indices.shrink_to_fit();
      }
    }
  }
  log_.push_back(std::move(e));
  // Drop superseded entries from the front so the log stays O(live events).
  std::size_t dead = 0;
  while (dead < log_.size() && !log_[dead].event.data) ++dead;
  if (dead > 0) log_.erase(log_.begin(), log_.begin() + static_cast<std::ptrdiff_t>(dead));
  changed_.notify_all();
  return seq_;
}

std::uint64_t LiveMap::add_scan(const PublishedScan& report, const PointCloud& cloud, const Transform& T_map_scan) {
  // Build the buffer outside the lock: the only large copy a scan costs.
  auto xyz = std::make_shared<std::string>(cloud.size() * 3 * sizeof(float), '\0');
  if (!cloud.empty()) {
    char* out = xyz->data();
    for (const Point3f& p : cloud.points) {
      const float v[3] = {p.x(), p.y(), p.z()};
      std::memcpy(out, v, sizeof v);
      out += sizeof v;
    }
  }
  json ev = {{"index", report.index}, {"points", cloud.size()}, {"accepted", report.accepted},
             {"pose", pose_json(T_map_scan)}};
  std::string data = ev.dump();

  std::lock_guard lock(mutex_);
  if (report.index < slot_.size() && slot_[report.index] >= 0)
    throw InvalidArgument(fmt::format("LiveMap::add_scan: scan index {} published twice", report.index));
  if (report.index >= slot_.size()) slot_.resize(report.index + 1, -1);
  slot_[report.index] = static_cast<std::ptrdiff_t>(scans_.size());
  scans_.push_back(Scan{report, std::move(xyz), cloud.size(), T_map_scan});
  if (report.accepted)
    points_ += cloud.size();
  else
    ++rejected_;
  total_ms_ += report.time_ms;
  last_ms_ = report.time_ms;
  const std::uint64_t s = append_locked(EventType::kScan, std::move(data));
  status_dirty_ = true;
  status_locked();
  return s;
}

std::uint64_t LiveMap::update_poses(std::uint64_t pose_version,
                                    const std::vector<std::pair<std::size_t, Transform>>& poses) {
  std::lock_guard lock(mutex_);
  pose_version_ = std::max(pose_version_, pose_version);
  std::vector<std::pair<std::size_t, Transform>> changed;
  for (const auto& [index, T] : poses) {
    if (index >= slot_.size() || slot_[index] < 0)
      throw InvalidArgument(fmt::format("LiveMap::update_poses: unknown scan index {}", index));
    Scan& s = scans_[static_cast<std::size_t>(slot_[index])];
    if (same_pose(s.pose, T)) continue;
    s.pose = T;
    changed.emplace_back(index, T);
  }
  if (changed.empty()) return 0;
  std::sort(changed.begin(), changed.end(), [](const auto& a, const auto& b) { return a.first < b.first; });
  json list = json::array();
  std::vector<std::size_t> indices;
  for (const auto& [index, T] : changed) {
    list.push_back({{"index", index}, {"pose", pose_json(T)}});
    indices.push_back(index);
  }
  indices.erase(std::unique(indices.begin(), indices.end()), indices.end());
  json ev = {{"pose_version", pose_version_}, {"poses", std::move(list)}};
  return append_locked(EventType::kPoses, ev.dump(), std::move(indices));
}

std::string LiveMap::status_event_json_locked() const {
  json j = {{"state", done_ ? "done" : "mapping"},
            {"scans", scans_.size()},
            {"points", points_},
            {"rejected", rejected_}};
  return j.dump();
}

void LiveMap::status_locked() {
  const auto now = std::chrono::steady_clock::now();
  const auto interval = std::chrono::duration<double>(params_.status_interval_s);
  if (!status_dirty_ || now - last_status_ < interval) return;
  status_dirty_ = false;
  last_status_ = now;
  append_locked(EventType::kStatus, status_event_json_locked());
}

void LiveMap::tick(bool force) {
  std::lock_guard lock(mutex_);
  if (force) last_status_ = {};
  status_locked();
}

void LiveMap::finish() {
  std::lock_guard lock(mutex_);
  if (done_) return;
  done_ = true;
  status_dirty_ = true;
  last_status_ = {};
  status_locked();
  append_locked(EventType::kDone, "{}");
}

void LiveMap::close() {
  std::lock_guard lock(mutex_);
  closed_ = true;
  changed_.notify_all();
}

std::string LiveMap::status_json() const {
  std::lock_guard lock(mutex_);
  json reports = json::array();
  for (const Scan& s : scans_) {
    const PublishedScan& r = s.report;
    reports.push_back({{"index", r.index}, {"accepted", r.accepted}, {"reason", r.reason},
                       {"iterations", r.iterations}, {"rmse", r.rmse}, {"inlier_ratio", r.inlier_ratio},
                       {"time_ms", r.time_ms}, {"points", s.count}});
  }
  const double mean = scans_.empty() ? 0.0 : total_ms_ / static_cast<double>(scans_.size());
  json j = {{"state", done_ ? "done" : "mapping"},
            {"scans", scans_.size()},
            {"points", points_},
            {"rejected", rejected_},
            {"strategy", strategy_},
            {"seq", seq_},
            {"pose_version", pose_version_},
            {"timing", {{"last_ms", last_ms_}, {"mean_ms", mean}, {"total_ms", total_ms_}}},
            {"scan_reports", std::move(reports)}};
  return j.dump();
}

std::string LiveMap::scans_json() const {
  std::lock_guard lock(mutex_);
  json list = json::array();
  for (const Scan& s : scans_)
    list.push_back({{"index", s.report.index}, {"points", s.count}, {"accepted", s.report.accepted},
                    {"pose", pose_json(s.pose)}});
  json j = {{"seq", seq_}, {"pose_version", pose_version_}, {"scans", std::move(list)}};
  return j.dump();
}

std::string LiveMap::trajectory_json() const {
  std::lock_guard lock(mutex_);
  json list = json::array();
  for (const Scan& s : scans_) list.push_back({{"index", s.report.index}, {"pose", pose_json(s.pose)}});
  json j = {{"poses", std::move(list)}};
  return j.dump();
}

MapSnapshot LiveMap::snapshot() const {
  std::lock_guard lock(mutex_);
  MapSnapshot m;
  m.seq = seq_;
  m.pose_version = pose_version_;
  m.scans.reserve(scans_.size());
  for (const Scan& s : scans_) m.scans.push_back({s.report.index, s.report.accepted, s.xyz, s.count, s.pose});
  return m;
}

std::optional<PointBuffer> LiveMap::points(std::size_t index, std::size_t stride) const {
  if (stride == 0) throw InvalidArgument("stride = 0 is out of range [1, inf)");
  std::shared_ptr<const std::string> xyz;
  std::size_t count = 0;
  {
    std::lock_guard lock(mutex_);
    if (index >= slot_.size() || slot_[index] < 0) return std::nullopt;
    const Scan& s = scans_[static_cast<std::size_t>(slot_[index])];
    xyz = s.xyz;
    count = s.count;
  }
  PointBuffer out;
  if (stride == 1) {
    out.count = count;
    out.bytes = *xyz;
    return out;
  }
  constexpr std::size_t kPoint = 3 * sizeof(float);
  out.count = (count + stride - 1) / stride;
  out.bytes.resize(out.count * kPoint);
  for (std::size_t i = 0, k = 0; i < count; i += stride, ++k)
    std::memcpy(out.bytes.data() + k * kPoint, xyz->data() + i * kPoint, kPoint);
  return out;
}

EventBatch LiveMap::events_after(std::uint64_t since, std::size_t max_events, std::chrono::milliseconds wait) const {
  std::unique_lock lock(mutex_);
  // No wait asked (the event loop's polls): a condition-variable wait with a zero timeout
  // still unlocks, calls futex and relocks, once per idle stream and poll.
  if (wait.count() > 0) changed_.wait_for(lock, wait, [&] { return closed_ || seq_ > since; });
  EventBatch batch;
  batch.last_seq = seq_;
  batch.closed = closed_;
  auto it = std::upper_bound(log_.begin(), log_.end(), since,
                             [](std::uint64_t s, const Entry& e) { return s < e.event.seq; });
  for (; it != log_.end() && batch.events.size() < max_events; ++it)
    if (it->event.data) batch.events.push_back(it->event);
  return batch;
}

std::uint64_t LiveMap::seq() const {
  std::lock_guard lock(mutex_);
  return seq_;
}
std::uint64_t LiveMap::pose_version() const {
  std::lock_guard lock(mutex_);
  return pose_version_;
}
std::size_t LiveMap::num_scans() const {
  std::lock_guard lock(mutex_);
  return scans_.size();
}
std::size_t LiveMap::num_points() const {
  std::lock_guard lock(mutex_);
  return points_;
}
bool LiveMap::done() const {
  std::lock_guard lock(mutex_);
  return done_;
}
std::size_t LiveMap::live_events() const {
  std::lock_guard lock(mutex_);
  std::size_t n = 0;
  for (const Entry& e : log_) n += e.event.data ? 1 : 0;
  return n;
}

}  // namespace rescuemap::server
