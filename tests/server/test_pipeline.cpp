// The mapping session (pipeline/mapping_session.hpp) as `serve` runs it: stages,
// the dump and final map sinks, the live map as an observer, resuming from a
// killed run's dump, and a clean stop in the middle.
#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <cstdint>
#include <filesystem>
#include <future>
#include <thread>

#include <nlohmann/json.hpp>

#include "common/temp_dir.hpp"
#include "fake_mapper.hpp"
#include "rescuemap/core/error.hpp"
#include "rescuemap/io/cloud_io.hpp"
#include "rescuemap/io/dump.hpp"
#include "rescuemap/pipeline/mapping_session.hpp"
#include "rescuemap/pipeline/sources.hpp"
#include "rescuemap/server/live_map_observer.hpp"

using namespace rescuemap;
using namespace rescuemap::server;
using namespace rescuemap::pipeline;
using namespace std::chrono_literals;
namespace fs = std::filesystem;
using rescuemap::testing::FakeMapper;

namespace {

std::vector<DumpScan> make_scans(int n) {
  std::vector<DumpScan> v;
  for (int i = 0; i < n; ++i) {
    DumpScan d;
    d.index = i;
    d.stamp = 9.0 * i;
    d.T_odom_scan = Transform::Identity();
    d.T_odom_scan.translation() = Eigen::Vector3d(0.5 * i, 0.0, 0.0);
    const int points = i == 2 ? 1 : 5 + i;  // scan 2 is rejected by the fake mapper
    for (int k = 0; k < points; ++k) d.cloud.points.emplace_back(static_cast<float>(k), static_cast<float>(i), 0.0f);
    v.push_back(d);
  }
  return v;
}

using rescuemap::testing::TempDir;

}  // namespace

TEST(MappingSession, MapsPublishesDumpsAndWritesTheMap) {
  TempDir tmp("pipeline");
  LiveMap live;
  auto fake = std::make_unique<FakeMapper>();
  FakeMapper* mapper = fake.get();
  SessionParams p;
  p.dump_dir = tmp.path() / "dump";
  p.map_dir = tmp.path() / "map";
  p.config_yaml = "profile: test\n";
  LiveMapObserver pipe_observer(live);
  p.observers.push_back(&pipe_observer);
  MappingSession pipe(make_memory_source(make_scans(8), "test scans"), std::move(fake), p);
  pipe.start();
  const SessionResult& r = pipe.wait();
  EXPECT_TRUE(r.error.empty()) << r.error;
  EXPECT_EQ(r.scans, 8u);
  EXPECT_EQ(r.rejected, 1u);
  EXPECT_FALSE(r.stopped);
  EXPECT_TRUE(mapper->finished());
  EXPECT_EQ(mapper->settles(), 0);  // unpaced: the mapper's own order, whatever the source's speed
  EXPECT_TRUE(pipe.finished());
  // Publisher: every scan, with the mapper's current poses (after loop closures).
  EXPECT_TRUE(live.done());
  const auto scans = nlohmann::json::parse(live.scans_json());
  ASSERT_EQ(scans["scans"].size(), 8u);
  for (const auto& s : scans["scans"]) {
    const int i = s["index"].get<int>();
    EXPECT_NEAR(s["pose"][3].get<double>(), mapper->pose(i).translation().x(), 1e-12) << i;
  }
  EXPECT_EQ(nlohmann::json::parse(live.status_json())["strategy"], "fake");
  // Dump: complete, every scan, and the last pose record of each scan matches.
  const DumpContents d = read_dump(p.dump_dir);
  EXPECT_TRUE(d.complete);
  EXPECT_EQ(d.config_yaml, "profile: test\n");
  ASSERT_EQ(d.scans.size(), 8u);
  EXPECT_EQ(d.scans[5].cloud.size(), 10u);
  std::vector<double> x(8, -1.0);
  for (const auto& u : d.pose_updates)
    for (const auto& [i, T] : u.poses) x[static_cast<std::size_t>(i)] = T.translation().x();
  for (int i = 0; i < 8; ++i) EXPECT_NEAR(x[static_cast<std::size_t>(i)], mapper->pose(i).translation().x(), 1e-12);
  // Final map: all points in the map frame.
  const PointCloud map = read_cloud(p.map_dir / "map.ply");
  EXPECT_EQ(map.size(), mapper->map_points().size());
  EXPECT_TRUE(fs::exists(p.map_dir / "trajectory.tum"));
  EXPECT_FALSE(fs::exists(p.map_dir / "map.tmp.ply"));
}

TEST(MappingSession, ResumesFromAKilledRunsDumpWithoutLosingCompletedScans) {
  TempDir tmp("resume");
  const fs::path dir = tmp.path() / "dump";
  {
    SessionParams p;
    p.dump_dir = dir;
    MappingSession first(make_memory_source(make_scans(6), "first run"), std::make_unique<FakeMapper>(), p);
    first.start();
    ASSERT_TRUE(first.wait().error.empty());
  }
  // Simulate a kill in the middle of writing scan 5: cut the file inside its
  // record (no end record) and give it the name of a dump still being written.
  const fs::path f = dir / "dump.rmd";
  const DumpContents before = read_dump(f);
  ASSERT_EQ(before.scans.size(), 6u);
  std::error_code ec;
  const auto size = fs::file_size(f);
  // The last scan record plus its pose record and the end record are at most this long.
  fs::resize_file(f, size - 200);
  fs::rename(f, dir / "dump.rmd.part");
  const DumpContents killed = read_dump(dir);
  ASSERT_TRUE(killed.truncated);
  const std::size_t kept = killed.scans.size();
  ASSERT_GE(kept, 4u);
  ASSERT_LE(kept, 5u);

  LiveMap live;
  SessionParams p;
  p.dump_dir = dir;
  LiveMapObserver second_observer(live);
  p.observers.push_back(&second_observer);
  MappingSession second(make_memory_source(make_scans(10), "second run"), std::make_unique<FakeMapper>(), p);
  EXPECT_EQ(second.resumed(), kept);
  second.start();
  const SessionResult& r = second.wait();
  ASSERT_TRUE(r.error.empty()) << r.error;
  EXPECT_EQ(r.scans, 10u);
  EXPECT_EQ(r.resumed, kept);
  const DumpContents after = read_dump(dir);
  EXPECT_TRUE(after.complete);
  ASSERT_EQ(after.scans.size(), 10u);
  for (int i = 0; i < 10; ++i) EXPECT_EQ(after.scans[static_cast<std::size_t>(i)].index, i);
  EXPECT_FALSE(fs::exists(dir / "dump.rmd.resume"));
  EXPECT_FALSE(fs::exists(dir / "dump.rmd.part"));
  EXPECT_EQ(live.num_scans(), 10u);
}

// Simulated time for the pacing: now() moves only by advance(). A wait returns
// when its deadline is reached or the pipeline stops (woken by the pipeline's
// condition variable on request_stop(), and re-checked every millisecond, so
// advance() needs no access to it).
class ManualClock final : public PaceClock {
 public:
  time_point now() const override { return time_point(std::chrono::nanoseconds(now_ns_.load())); }
  void advance(std::chrono::nanoseconds d) { now_ns_ += d.count(); }
  void wait_until(std::unique_lock<std::mutex>& lock, std::condition_variable& cv, time_point deadline,
                  const std::function<bool()>& stopped) override {
    waiting_for_ns_ = deadline.time_since_epoch().count();
    while (!stopped() && now() < deadline) cv.wait_for(lock, 1ms);
    waiting_for_ns_ = -1;
  }
  // The simulated time the source waits for, or -1 when it does not wait.
  std::chrono::nanoseconds waiting_for() const { return std::chrono::nanoseconds(waiting_for_ns_.load()); }

 private:
  std::atomic<std::int64_t> now_ns_{0};
  std::atomic<std::int64_t> waiting_for_ns_{-1};
};

// Polls until pred() holds. The 30 s are a guard against a hang, not a bound
// on behaviour: every expectation below is on simulated time.
template <typename Pred>
bool eventually(Pred pred) {
  const auto give_up = std::chrono::steady_clock::now() + 30s;
  while (!pred()) {
    if (std::chrono::steady_clock::now() > give_up) return false;
    std::this_thread::sleep_for(1ms);
  }
  return true;
}

TEST(MappingSession, PacesALiveSourceAndStopEndsAWaitMidPeriod) {
  TempDir tmp("stop");
  auto clock = std::make_shared<ManualClock>();
  SessionParams p;
  p.dump_dir = tmp.path() / "dump";
  p.map_dir = tmp.path() / "map";
  p.scan_period_s = 0.3;  // a paced live source (the memory source is not a replay)
  p.clock = clock;
  LiveMap live;
  LiveMapObserver pipe_observer(live);
  p.observers.push_back(&pipe_observer);
  auto fake = std::make_unique<FakeMapper>();
  const FakeMapper* mapper = fake.get();
  MappingSession pipe(make_memory_source(make_scans(100), "paced"), std::move(fake), p);
  pipe.start();
  // The first scan goes at once (simulated time 0), the next one waits for 0.3 s.
  ASSERT_TRUE(eventually([&] { return clock->waiting_for() == 300ms; }));
  EXPECT_TRUE(eventually([&] { return live.num_scans() == 1; }));
  // No scan waiting on a paced run: the mapper was asked to apply what it held for the next.
  EXPECT_TRUE(eventually([&] { return mapper->settles() >= 1; }));
  // One simulated second: the scans of 0.3, 0.6 and 0.9 s go, the source then waits for 1.2 s.
  clock->advance(1000ms);
  ASSERT_TRUE(eventually([&] { return clock->waiting_for() == 1200ms; }));
  ASSERT_TRUE(eventually([&] { return live.num_scans() == 4; }));
  // Simulated time never reaches 1.2 s: only the stop can end the wait.
  pipe.request_stop();
  auto joined = std::async(std::launch::async, [&] { return pipe.wait(); });
  if (joined.wait_for(30s) != std::future_status::ready) {
    ADD_FAILURE() << "request_stop() did not end the paced wait";
    clock->advance(std::chrono::hours(1));  // release the source so the test can end
  }
  const SessionResult r = joined.get();
  EXPECT_TRUE(r.stopped);
  EXPECT_EQ(r.scans, 4u);
  const DumpContents d = read_dump(p.dump_dir);
  EXPECT_TRUE(d.complete);
  EXPECT_EQ(d.scans.size(), r.scans);
  EXPECT_TRUE(fs::exists(p.map_dir / "map.ply"));
  EXPECT_TRUE(live.done());
  EXPECT_EQ(live.num_scans(), r.scans);
}

// A recording at its own clock: scan k waits for (stamp_k - stamp_0) / speed-up after
// the first, whatever the gaps (irregular here), on simulated time.
TEST(MappingSession, PacesARecordingByItsStamps) {
  auto clock = std::make_shared<ManualClock>();
  SessionParams p;
  p.stamp_speedup = 2.0;
  p.scan_period_s = 5.0;  // the stamps win over a fixed period
  p.clock = clock;
  LiveMap live;
  LiveMapObserver pipe_observer(live);
  p.observers.push_back(&pipe_observer);
  std::vector<DumpScan> scans = make_scans(5);
  // Epoch-sized stamps whose differences are exact in double (quarters of a second).
  const double stamps[] = {1.7e9 + 0.0, 1.7e9 + 0.5, 1.7e9 + 1.75, 1.7e9 + 2.0, 1.7e9 + 4.0};
  for (std::size_t i = 0; i < scans.size(); ++i) scans[i].stamp = stamps[i];
  MappingSession pipe(make_memory_source(std::move(scans), "bag-like", true), std::make_unique<FakeMapper>(), p);
  pipe.start();
  // Scan 0 at once, scan 1 at 0.5 s / 2.
  ASSERT_TRUE(eventually([&] { return clock->waiting_for() == 250ms; }));
  EXPECT_TRUE(eventually([&] { return live.num_scans() == 1; }));
  EXPECT_EQ(live.num_scans(), 1u);
  clock->advance(300ms);  // 0.30 s: scan 1 goes, scan 2 waits for 1.75 s / 2
  ASSERT_TRUE(eventually([&] { return clock->waiting_for() == 875ms; }));
  EXPECT_TRUE(eventually([&] { return live.num_scans() == 2; }));
  clock->advance(800ms);  // 1.10 s: scans 2 (0.875 s) and 3 (1.0 s) go, scan 4 waits for 2.0 s
  ASSERT_TRUE(eventually([&] { return clock->waiting_for() == 2000ms; }));
  ASSERT_TRUE(eventually([&] { return live.num_scans() == 4; }));
  clock->advance(900ms);  // 2.00 s
  const SessionResult r = pipe.wait();
  EXPECT_FALSE(r.stopped);
  EXPECT_EQ(r.scans, 5u);
}

TEST(MappingSession, StampPacingNeedsASourceWithItsOwnClock) {
  SessionParams p;
  p.stamp_speedup = 1.0;
  EXPECT_THROW(MappingSession(make_memory_source(make_scans(3), "x"), std::make_unique<FakeMapper>(), p),
               InvalidArgument);
  p.stamp_speedup = -1.0;
  EXPECT_THROW(MappingSession(make_memory_source(make_scans(3), "x", true), std::make_unique<FakeMapper>(), p),
               InvalidArgument);
}

TEST(MappingSession, BadParamsAreRefused) {
  SessionParams p;
  p.queue_capacity = 0;
  EXPECT_THROW(MappingSession(make_memory_source({}, "x"), std::make_unique<FakeMapper>(), p), InvalidArgument);
  p.queue_capacity = 2;
  p.scan_period_s = -1;
  EXPECT_THROW(MappingSession(make_memory_source({}, "x"), std::make_unique<FakeMapper>(), p), InvalidArgument);
}
