// LiveMap: the published state and its event log (replay, superseding, coalescing).
#include <gtest/gtest.h>

#include <chrono>
#include <cstring>
#include <map>
#include <thread>

#include <nlohmann/json.hpp>

#include "rescuemap/core/error.hpp"
#include "rescuemap/server/live_map.hpp"

using namespace rescuemap;
using namespace rescuemap::server;
using nlohmann::json;

namespace {

PointCloud cloud_of(int n, float offset) {
  PointCloud c;
  for (int i = 0; i < n; ++i) c.points.emplace_back(offset + static_cast<float>(i), 2.0f * static_cast<float>(i), -1.0f);
  return c;
}

Transform shifted(double x) {
  Transform T = Transform::Identity();
  T.translation() = Eigen::Vector3d(x, 0.5, 0.0);
  return T;
}

PublishedScan report(std::size_t i, bool accepted = true) {
  PublishedScan r;
  r.index = i;
  r.accepted = accepted;
  r.reason = accepted ? "" : "too few correspondences";
  r.iterations = 7;
  r.rmse = 0.01;
  r.inlier_ratio = 0.8;
  r.time_ms = 10.0 * static_cast<double>(i + 1);
  return r;
}

// Applies events to a client-side model, as the viewer does: index -> pose x.
struct ClientModel {
  std::map<std::size_t, double> x;
  std::uint64_t last = 0;
  int duplicates = 0;
  void apply(const MapEvent& e) {
    EXPECT_GT(e.seq, last) << "ids must be strictly increasing";
    last = e.seq;
    const json d = json::parse(*e.data);
    if (e.type == EventType::kScan) {
      const auto i = d["index"].get<std::size_t>();
      if (x.count(i)) ++duplicates;
      x[i] = d["pose"][3].get<double>();
    } else if (e.type == EventType::kPoses) {
      for (const auto& p : d["poses"]) x[p["index"].get<std::size_t>()] = p["pose"][3].get<double>();
    }
  }
  void drain(const LiveMap& m, std::size_t batch = 3) {
    for (;;) {
      const EventBatch b = m.events_after(last, batch, std::chrono::milliseconds(0));
      if (b.events.empty()) return;
      for (const auto& e : b.events) apply(e);
    }
  }
};

}  // namespace

TEST(LiveMap, StatusSnapshotAndPointsFollowTheScans) {
  LiveMap m;
  m.set_strategy("metascan");
  m.add_scan(report(0), cloud_of(5, 0.0f), shifted(1.0));
  m.add_scan(report(1, false), cloud_of(3, 10.0f), shifted(2.0));
  const json s = json::parse(m.status_json());
  EXPECT_EQ(s["state"], "mapping");
  EXPECT_EQ(s["scans"], 2);
  EXPECT_EQ(s["points"], 5);  // accepted scans only
  EXPECT_EQ(s["rejected"], 1);
  EXPECT_EQ(s["strategy"], "metascan");
  EXPECT_DOUBLE_EQ(s["timing"]["total_ms"].get<double>(), 30.0);
  EXPECT_DOUBLE_EQ(s["timing"]["mean_ms"].get<double>(), 15.0);
  EXPECT_DOUBLE_EQ(s["timing"]["last_ms"].get<double>(), 20.0);
  ASSERT_EQ(s["scan_reports"].size(), 2u);
  EXPECT_EQ(s["scan_reports"][1]["reason"], "too few correspondences");
  EXPECT_EQ(s["scan_reports"][1]["points"], 3);

  const json sc = json::parse(m.scans_json());
  EXPECT_EQ(sc["seq"].get<std::uint64_t>(), m.seq());
  ASSERT_EQ(sc["scans"].size(), 2u);
  EXPECT_DOUBLE_EQ(sc["scans"][1]["pose"][3].get<double>(), 2.0);  // row-major: t_x is element 3
  EXPECT_DOUBLE_EQ(sc["scans"][1]["pose"][15].get<double>(), 1.0);

  const auto buf = m.points(1);
  ASSERT_TRUE(buf);
  EXPECT_EQ(buf->count, 3u);
  ASSERT_EQ(buf->bytes.size(), 36u);
  float xyz[9];
  std::memcpy(xyz, buf->bytes.data(), 36);
  EXPECT_FLOAT_EQ(xyz[3], 11.0f);
  EXPECT_FLOAT_EQ(xyz[4], 2.0f);
  EXPECT_FLOAT_EQ(xyz[5], -1.0f);
  const auto strided = m.points(0, 2);  // points 0, 2, 4
  ASSERT_TRUE(strided);
  EXPECT_EQ(strided->count, 3u);
  std::memcpy(xyz, strided->bytes.data(), 36);
  EXPECT_FLOAT_EQ(xyz[3], 2.0f);
  EXPECT_FLOAT_EQ(xyz[6], 4.0f);
  EXPECT_FALSE(m.points(7));
  EXPECT_THROW(m.points(0, 0), InvalidArgument);
  EXPECT_THROW(m.add_scan(report(0), cloud_of(1, 0.0f), shifted(0.0)), InvalidArgument);
}

TEST(LiveMap, ReplayFromAnyPointGivesTheSameFinalState) {
  LiveMapParams p;
  p.status_interval_s = 60.0;  // status coalesced away except the first and the final one
  LiveMap m(p);
  for (std::size_t i = 0; i < 6; ++i) {
    m.add_scan(report(i), cloud_of(2, 0.0f), shifted(static_cast<double>(i)));
    if (i >= 2) {
      // Loop closing style correction of every earlier scan, then of one scan only.
      std::vector<std::pair<std::size_t, Transform>> all;
      for (std::size_t k = 0; k < i; ++k) all.emplace_back(k, shifted(100.0 * static_cast<double>(i) + static_cast<double>(k)));
      m.update_poses(i, all);
      m.update_poses(i, {{0, shifted(-static_cast<double>(i))}});
    }
  }
  m.finish();
  EXPECT_TRUE(m.done());
  ClientModel full;
  full.drain(m);
  EXPECT_EQ(full.duplicates, 0);
  ASSERT_EQ(full.x.size(), 6u);
  EXPECT_DOUBLE_EQ(full.x[0], -5.0);
  EXPECT_DOUBLE_EQ(full.x[4], 504.0);
  EXPECT_DOUBLE_EQ(full.x[5], 5.0);
  // The log keeps O(scans) live events although 2 pose events per scan were made.
  EXPECT_LE(m.live_events(), 6u + 2u + 2u + 1u);

  // The snapshot agrees with the replayed state.
  const json sc = json::parse(m.scans_json());
  for (const auto& s : sc["scans"]) EXPECT_DOUBLE_EQ(s["pose"][3].get<double>(), full.x[s["index"].get<std::size_t>()]);
  const json st = json::parse(m.status_json());
  EXPECT_EQ(st["state"], "done");
}

TEST(LiveMap, ClientCutMidRunResumesWithNothingMissingOrDuplicated) {
  LiveMap m;
  ClientModel client;
  for (std::size_t i = 0; i < 10; ++i) {
    m.add_scan(report(i), cloud_of(1, 0.0f), shifted(static_cast<double>(i)));
    if (i % 3 == 2) {
      std::vector<std::pair<std::size_t, Transform>> all;
      for (std::size_t k = 0; k <= i; ++k) all.emplace_back(k, shifted(1000.0 + static_cast<double>(k + i)));
      m.update_poses(i, all);
    }
    if (i == 4) client.drain(m);  // connected for a while, then the network drops
  }
  client.drain(m);  // reconnect with since = last id seen
  m.finish();
  client.drain(m);
  EXPECT_EQ(client.duplicates, 0);
  const json sc = json::parse(m.scans_json());
  ASSERT_EQ(client.x.size(), sc["scans"].size());
  for (const auto& s : sc["scans"])
    EXPECT_DOUBLE_EQ(s["pose"][3].get<double>(), client.x[s["index"].get<std::size_t>()]);

  // A late client: snapshot + events after its seq reach the same state.
  LiveMap m2;
  m2.add_scan(report(0), cloud_of(1, 0.0f), shifted(0.0));
  const json snap = json::parse(m2.scans_json());
  ClientModel late;
  for (const auto& s : snap["scans"]) late.x[s["index"].get<std::size_t>()] = s["pose"][3].get<double>();
  late.last = snap["seq"].get<std::uint64_t>();
  m2.add_scan(report(1), cloud_of(1, 0.0f), shifted(1.0));
  m2.update_poses(1, {{0, shifted(7.0)}});
  late.drain(m2);
  EXPECT_EQ(late.duplicates, 0);
  EXPECT_DOUBLE_EQ(late.x[0], 7.0);
  EXPECT_DOUBLE_EQ(late.x[1], 1.0);
}

TEST(LiveMap, UnchangedPosesMakeNoEventAndUnknownIndicesThrow) {
  LiveMap m;
  m.add_scan(report(0), cloud_of(1, 0.0f), shifted(0.0));
  const auto s = m.seq();
  EXPECT_EQ(m.update_poses(1, {{0, shifted(0.0)}}), 0u);
  EXPECT_EQ(m.seq(), s);
  EXPECT_THROW(m.update_poses(1, {{3, shifted(0.0)}}), InvalidArgument);
}

TEST(LiveMap, StatusEventsAreCoalesced) {
  LiveMapParams p;
  p.status_interval_s = 0.2;
  LiveMap m(p);
  for (std::size_t i = 0; i < 50; ++i) m.add_scan(report(i), cloud_of(1, 0.0f), shifted(0.0));
  auto b = m.events_after(0, 1000, std::chrono::milliseconds(0));
  int status = 0;
  for (const auto& e : b.events) status += e.type == EventType::kStatus ? 1 : 0;
  EXPECT_EQ(status, 1);  // only the newest status event stays live
  std::this_thread::sleep_for(std::chrono::milliseconds(250));
  m.tick();
  b = m.events_after(0, 1000, std::chrono::milliseconds(0));
  ASSERT_FALSE(b.events.empty());
  EXPECT_EQ(b.events.back().type, EventType::kStatus);
  EXPECT_EQ(json::parse(*b.events.back().data)["scans"], 50);
  const auto seq = m.seq();
  m.tick(true);  // nothing changed: no new event
  EXPECT_EQ(m.seq(), seq);
  EXPECT_THROW(LiveMap(LiveMapParams{0.0}), InvalidArgument);
}

TEST(LiveMap, WaitingReaderWakesOnNewEventAndOnClose) {
  LiveMap m;
  std::thread writer([&] {
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
    m.add_scan(report(0), cloud_of(1, 0.0f), shifted(0.0));
  });
  const auto t0 = std::chrono::steady_clock::now();
  const EventBatch b = m.events_after(0, 10, std::chrono::seconds(10));
  EXPECT_LT(std::chrono::steady_clock::now() - t0, std::chrono::seconds(5));
  EXPECT_FALSE(b.events.empty());
  writer.join();
  std::thread closer([&] {
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
    m.close();
  });
  const EventBatch c = m.events_after(m.seq(), 10, std::chrono::seconds(10));
  EXPECT_TRUE(c.closed);
  closer.join();
}
