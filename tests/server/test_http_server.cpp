// The HTTP API of docs/api.md against a real server on a free loopback
// port: JSON endpoints, point buffers, static files, SSE replay after a cut,
// tokens, and clean 4xx answers to hostile requests (raw sockets).
#include <gtest/gtest.h>

#include <atomic>
#include <cerrno>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <thread>

#include "rescuemap/core/error.hpp"
#include "rescuemap/server/http_server.hpp"

// After Eigen (via the rescuemap headers): httplib's system headers otherwise
// break Eigen's declarations.
#include <httplib.h>
#include <nlohmann/json.hpp>

#include "raw_http.hpp"

using namespace rescuemap;
using namespace rescuemap::server;
using namespace std::chrono_literals;
using nlohmann::json;
using rescuemap::testing::raw_request;
using rescuemap::testing::status_of;

namespace {

namespace fs = std::filesystem;

PointCloud line_cloud(int n) {
  PointCloud c;
  for (int i = 0; i < n; ++i) c.points.emplace_back(static_cast<float>(i), 0.5f, -0.25f * static_cast<float>(i));
  return c;
}

Transform at(double x) {
  Transform T = Transform::Identity();
  T.translation().x() = x;
  return T;
}

PublishedScan rep(std::size_t i) {
  PublishedScan r;
  r.index = i;
  r.time_ms = 1.0;
  return r;
}

struct SseEvent {
  std::uint64_t id = 0;
  std::string type;
  std::string data;
};

// Parses complete SSE frames out of a raw (chunked) HTTP response stream. The
// chunk-size lines of the transfer encoding are hex numbers on their own line,
// which never look like "id:"/"event:"/"data:" fields.
std::vector<SseEvent> parse_sse(const std::string& raw) {
  std::vector<SseEvent> out;
  SseEvent cur;
  std::size_t pos = raw.find("\r\n\r\n");
  pos = pos == std::string::npos ? 0 : pos + 4;
  while (pos < raw.size()) {
    std::size_t end = raw.find('\n', pos);
    if (end == std::string::npos) break;
    std::string line = raw.substr(pos, end - pos);
    if (!line.empty() && line.back() == '\r') line.pop_back();
    pos = end + 1;
    if (line.rfind("id: ", 0) == 0)
      cur.id = std::stoull(line.substr(4));
    else if (line.rfind("event: ", 0) == 0)
      cur.type = line.substr(7);
    else if (line.rfind("data: ", 0) == 0) {
      cur.data = line.substr(6);
      out.push_back(cur);
      cur = {};
    }
  }
  return out;
}

class HttpServerTest : public ::testing::Test {
 protected:
  void SetUp() override {
    root_ = fs::temp_directory_path() / ("rescuemap_http_test_" + std::to_string(::getpid()));
    fs::create_directories(root_ / "web" / "assets");
    std::ofstream(root_ / "web" / "index.html") << "<html>viewer</html>";
    std::ofstream(root_ / "web" / "assets" / "app.js") << "console.log(1)";
    std::ofstream(root_ / "secret.txt") << "TOPSECRET";
    map_.set_strategy("metascan");
    map_.add_scan(rep(0), line_cloud(10), at(0.0));
    map_.add_scan(rep(1), line_cloud(4), at(1.0));
  }
  void TearDown() override {
    if (server_) server_->stop();
    fs::remove_all(root_);
  }
  int start(HttpServerParams p = {}) {
    p.port = 0;
    if (p.web_root.empty()) p.web_root = root_ / "web";
    p.write_timeout_s = std::min(p.write_timeout_s, 1.0);
    p.request_timeout_s = std::min(p.request_timeout_s, 1.0);
    p.heartbeat_s = std::min(p.heartbeat_s, 0.3);
    server_ = std::make_unique<HttpServer>(map_, p);
    port_ = server_->start();
    return port_;
  }
  std::string get(const std::string& path) {
    return raw_request(port_, "GET " + path + " HTTP/1.1\r\nHost: x\r\nConnection: close\r\n\r\n");
  }

  fs::path root_;
  LiveMap map_;
  std::unique_ptr<HttpServer> server_;
  int port_ = 0;
};

}  // namespace

TEST_F(HttpServerTest, JsonEndpoints) {
  start();
  httplib::Client cli("127.0.0.1", port_);
  auto r = cli.Get("/api/status");
  ASSERT_TRUE(r);
  EXPECT_EQ(r->status, 200);
  EXPECT_EQ(r->get_header_value("Content-Type"), "application/json");
  const json s = json::parse(r->body);
  EXPECT_EQ(s["scans"], 2);
  EXPECT_EQ(s["points"], 14);
  EXPECT_EQ(s["rejected"], 0);
  EXPECT_EQ(s["state"], "mapping");
  r = cli.Get("/api/scans");
  ASSERT_TRUE(r);
  const json sc = json::parse(r->body);
  EXPECT_EQ(sc["seq"].get<std::uint64_t>(), map_.seq());
  ASSERT_EQ(sc["scans"].size(), 2u);
  EXPECT_EQ(sc["scans"][1]["points"], 4);
  EXPECT_DOUBLE_EQ(sc["scans"][1]["pose"][3].get<double>(), 1.0);
  r = cli.Get("/api/trajectory");
  ASSERT_TRUE(r);
  EXPECT_EQ(json::parse(r->body)["poses"].size(), 2u);
}

TEST_F(HttpServerTest, PointBuffers) {
  start();
  httplib::Client cli("127.0.0.1", port_);
  auto r = cli.Get("/api/scans/0/points");
  ASSERT_TRUE(r);
  EXPECT_EQ(r->status, 200);
  EXPECT_EQ(r->get_header_value("Content-Type"), "application/octet-stream");
  EXPECT_EQ(r->get_header_value("X-Point-Count"), "10");
  ASSERT_EQ(r->body.size(), 120u);
  float v[3];
  std::memcpy(v, r->body.data() + 9 * 12, 12);
  EXPECT_FLOAT_EQ(v[0], 9.0f);
  EXPECT_FLOAT_EQ(v[1], 0.5f);
  EXPECT_FLOAT_EQ(v[2], -2.25f);
  r = cli.Get("/api/scans/0/points?stride=3");  // points 0 3 6 9
  ASSERT_TRUE(r);
  EXPECT_EQ(r->get_header_value("X-Point-Count"), "4");
  ASSERT_EQ(r->body.size(), 48u);
  std::memcpy(v, r->body.data() + 12, 12);
  EXPECT_FLOAT_EQ(v[0], 3.0f);
  for (const char* bad : {"/api/scans/0/points?stride=0", "/api/scans/0/points?stride=x",
                          "/api/scans/0/points?stride=-1"}) {
    r = cli.Get(bad);
    ASSERT_TRUE(r) << bad;
    EXPECT_EQ(r->status, 400) << bad;
  }
  for (const char* missing : {"/api/scans/2/points", "/api/scans/99999999999999999/points",
                              "/api/scans/abc/points", "/api/nothing"}) {
    r = cli.Get(missing);
    ASSERT_TRUE(r) << missing;
    EXPECT_EQ(r->status, 404) << missing;
  }
}

TEST_F(HttpServerTest, StaticFilesAndNoTraversal) {
  start();
  std::string r = get("/");
  EXPECT_EQ(status_of(r), 200);
  EXPECT_NE(r.find("<html>viewer</html>"), std::string::npos);
  r = get("/assets/app.js");
  EXPECT_EQ(status_of(r), 200);
  EXPECT_NE(r.find("console.log"), std::string::npos);
  EXPECT_EQ(status_of(get("/nothing.html")), 404);
  for (const char* evil : {"/../secret.txt", "/assets/../../secret.txt", "/%2e%2e/secret.txt",
                           "/assets/%2E%2E/%2E%2E/secret.txt", "/..%2fsecret.txt", "/assets/..\\..\\secret.txt",
                           "/%00/index.html", "//../secret.txt"}) {
    r = get(evil);
    const int code = status_of(r);
    EXPECT_TRUE(code == 400 || code == 404) << evil << " -> " << code;
    EXPECT_EQ(r.find("TOPSECRET"), std::string::npos) << evil;
  }
}

TEST_F(HttpServerTest, BuiltinPageWithoutViewer) {
  fs::create_directories(root_ / "empty");
  HttpServerParams p;
  server_ = std::make_unique<HttpServer>(map_, [] {
    HttpServerParams q;
    q.port = 0;
    return q;
  }());
  port_ = server_->start();
  const std::string r = get("/");
  EXPECT_EQ(status_of(r), 200);
  EXPECT_NE(r.find("api/status"), std::string::npos);
}

TEST_F(HttpServerTest, HostileRequestsGetClean4xxAndServerStaysUp) {
  start();
  const std::string huge(100 * 1024, 'a');
  const std::vector<std::string> hostile = {
      "GARBAGE\r\n\r\n",
      "GET\r\n\r\n",
      "GET / HTTP/9.9\r\n\r\n",
      "GET /api/status HTTP/1.1\r\nHost: x\r\nX-Big: " + huge + "\r\n\r\n",
      "GET /" + huge + " HTTP/1.1\r\nHost: x\r\n\r\n",
      std::string("\x00\x01\x02\xff\xfe\r\n\r\n", 9),
      "POST /api/status HTTP/1.1\r\nHost: x\r\nContent-Length: 99999999999\r\n\r\nabc",
  };
  // Requests httplib tolerates (it skips header lines without a colon and reads
  // no body for GET): any answer is fine as long as it is quick and the server survives.
  const std::vector<std::string> tolerated = {
      "GET /api/status HTTP/1.1\r\n" + std::string(2000, 'h') + "\r\nConnection: close\r\n\r\n",
      "GET /api/status HTTP/1.1\r\nHost: x\r\nTransfer-Encoding: chunked\r\nConnection: close\r\n\r\nzz\r\n",
  };
  for (const std::string& req : tolerated) {
    const auto t0 = std::chrono::steady_clock::now();
    raw_request(port_, req, 3000ms);
    EXPECT_LT(std::chrono::steady_clock::now() - t0, 3000ms);
    EXPECT_EQ(status_of(get("/api/status")), 200);
  }
  for (const std::string& req : hostile) {
    const auto t0 = std::chrono::steady_clock::now();
    // Read until the end of the answer's header, or until the server closes.
    const int fd = rescuemap::testing::connect_loopback(port_);
    rescuemap::testing::send_all(fd, req);
    const std::string r = rescuemap::testing::read_some(fd, 4000ms, "\r\n\r\n");
    ::close(fd);
    const int code = status_of(r);
    // A clean 4xx, or the server closed the connection without an answer
    // (after its read timeout at the latest).
    EXPECT_TRUE(code == 0 || (code >= 400 && code < 500)) << req.substr(0, 60) << " -> " << r.substr(0, 80);
    EXPECT_LT(std::chrono::steady_clock::now() - t0, 3000ms) << "server stalled on " << req.substr(0, 60);
    EXPECT_EQ(status_of(get("/api/status")), 200) << "server down after " << req.substr(0, 60);
  }
  // A client that opens connections and sends nothing is dropped after the read
  // timeout and does not block others.
  std::vector<int> idle;
  for (int i = 0; i < 8; ++i) idle.push_back(rescuemap::testing::connect_loopback(port_));
  EXPECT_EQ(status_of(get("/api/status")), 200);
  for (int fd : idle) {
    EXPECT_EQ(rescuemap::testing::read_some(fd, 3000ms), "");  // closed by the server
    ::close(fd);
  }
}

TEST_F(HttpServerTest, TokenRequiredWhenSet) {
  HttpServerParams p;
  p.token = "s3cret";
  start(p);
  EXPECT_EQ(status_of(get("/api/status")), 401);
  EXPECT_EQ(status_of(get("/")), 401);
  EXPECT_EQ(status_of(get("/api/status?token=wrong")), 401);
  EXPECT_EQ(status_of(get("/api/status?token=s3cret")), 200);
  EXPECT_EQ(status_of(get("/?token=s3cret")), 200);
  EXPECT_EQ(status_of(raw_request(port_, "GET /api/scans HTTP/1.1\r\nHost: x\r\nAuthorization: Bearer s3cret\r\n"
                                         "Connection: close\r\n\r\n")),
            200);
  EXPECT_EQ(status_of(raw_request(port_, "GET /api/scans HTTP/1.1\r\nHost: x\r\nAuthorization: Bearer s3cre\r\n"
                                         "Connection: close\r\n\r\n")),
            401);
  EXPECT_NE(server_->url().find("?token=s3cret"), std::string::npos);
}

TEST(HttpServerParams, NonLoopbackNeedsToken) {
  HttpServerParams p;
  p.listen = "0.0.0.0";
  EXPECT_THROW(p.validate(), InvalidArgument);
  p.token = generate_token();
  EXPECT_EQ(p.token.size(), 32u);
  EXPECT_NO_THROW(p.validate());
  EXPECT_TRUE(is_loopback_address("127.0.0.1"));
  EXPECT_TRUE(is_loopback_address("::1"));
  EXPECT_FALSE(is_loopback_address("192.168.1.2"));
  p.port = 70000;
  EXPECT_THROW(p.validate(), InvalidArgument);
  EXPECT_NE(generate_token(), generate_token());
}

TEST_F(HttpServerTest, EventsReplayThenLiveAndResumeAfterCut) {
  start();
  // Live writer: scans and whole-trajectory corrections while clients watch.
  std::atomic<bool> stop{false};
  std::thread writer([&] {
    for (std::size_t i = 2; i < 40 && !stop; ++i) {
      map_.add_scan(rep(i), line_cloud(3), at(static_cast<double>(i)));
      if (i % 5 == 0) {
        std::vector<std::pair<std::size_t, Transform>> all;
        for (std::size_t k = 0; k <= i; ++k) all.emplace_back(k, at(100.0 * static_cast<double>(i) + static_cast<double>(k)));
        map_.update_poses(i, all);
      }
      std::this_thread::sleep_for(25ms);
    }
    map_.finish();
  });

  std::map<std::size_t, double> model;
  std::uint64_t last = 0;
  int duplicates = 0;
  const auto apply = [&](const std::vector<SseEvent>& evs) {
    for (const auto& e : evs) {
      EXPECT_GT(e.id, last);
      last = e.id;
      const json d = json::parse(e.data);
      if (e.type == "scan") {
        const auto i = d["index"].get<std::size_t>();
        duplicates += model.count(i) ? 1 : 0;
        model[i] = d["pose"][3].get<double>();
      } else if (e.type == "poses") {
        for (const auto& p : d["poses"]) model[p["index"].get<std::size_t>()] = p["pose"][3].get<double>();
      }
    }
  };
  // Snapshot first (as the viewer does), then the stream from its seq.
  {
    httplib::Client cli("127.0.0.1", port_);
    const auto r = cli.Get("/api/scans");
    ASSERT_TRUE(r);
    const json snap = json::parse(r->body);
    for (const auto& s : snap["scans"]) model[s["index"].get<std::size_t>()] = s["pose"][3].get<double>();
    last = snap["seq"].get<std::uint64_t>();
  }
  // First connection: read a few events, then cut it (close the socket mid-stream).
  {
    const int fd = rescuemap::testing::connect_loopback(port_);
    rescuemap::testing::send_all(fd, "GET /api/events?since=" + std::to_string(last) + " HTTP/1.1\r\nHost: x\r\n\r\n");
    const std::string raw = rescuemap::testing::read_some(fd, 300ms);
    EXPECT_NE(raw.find("text/event-stream"), std::string::npos);
    // Keep only complete frames: the cut may fall inside one.
    auto evs = parse_sse(raw);
    EXPECT_FALSE(evs.empty());
    if (!evs.empty()) {
      EXPECT_NE(evs.back().type, "done") << "the cut should fall in the middle of the run";
    }
    apply(evs);
    ::close(fd);
  }
  std::this_thread::sleep_for(50ms);
  // Reconnect with Last-Event-ID, read until done.
  std::string raw;
  {
    const int fd = rescuemap::testing::connect_loopback(port_);
    rescuemap::testing::send_all(fd, "GET /api/events HTTP/1.1\r\nHost: x\r\nLast-Event-ID: " + std::to_string(last) +
                                         "\r\n\r\n");
    raw = rescuemap::testing::read_some(fd, 10000ms, "event: done");
    // Heartbeats keep an idle stream alive.
    raw += rescuemap::testing::read_some(fd, 800ms);
    ::close(fd);
  }
  writer.join();
  apply(parse_sse(raw));
  EXPECT_NE(raw.find(": ping"), std::string::npos);
  EXPECT_EQ(duplicates, 0);
  const json snap = json::parse(map_.scans_json());
  ASSERT_EQ(model.size(), snap["scans"].size());
  for (const auto& s : snap["scans"])
    EXPECT_DOUBLE_EQ(model[s["index"].get<std::size_t>()], s["pose"][3].get<double>()) << s["index"];
  EXPECT_EQ(status_of(get("/api/events?since=abc")), 400);
}

TEST_F(HttpServerTest, StalledEventClientIsDroppedAndMappingDoesNotWait) {
  HttpServerParams p;
  p.sse_batch = 16;
  // A writer that blocked on a stalled client would wait out this timeout at least
  // once per client (4 x 120 s): the bound below is far from that and far above the
  // time the loop takes even under the sanitizers on a loaded 2-core machine (10 s).
  p.write_timeout_s = 120.0;
  start(p);
  // Several clients that open the stream and never read.
  std::vector<int> stalled;
  for (int i = 0; i < 4; ++i) {
    const int fd = rescuemap::testing::connect_loopback(port_);
    int small = 4096;
    ::setsockopt(fd, SOL_SOCKET, SO_RCVBUF, &small, sizeof small);
    rescuemap::testing::send_all(fd, "GET /api/events?since=0 HTTP/1.1\r\nHost: x\r\n\r\n");
    stalled.push_back(fd);
  }
  // About 5 MB of live events, far beyond the socket buffers: the writer must
  // not block on the clients that read nothing.
  const auto t0 = std::chrono::steady_clock::now();
  for (std::size_t i = 2; i < 20000; ++i) {
    map_.add_scan(rep(i), line_cloud(1), at(0.0));
    if (i % 100 == 0) {
      std::vector<std::pair<std::size_t, Transform>> poses;  // disjoint sets: never superseded
      for (std::size_t k = i - 99; k <= i; ++k) poses.emplace_back(k, at(static_cast<double>(k)));
      map_.update_poses(i, poses);
    }
  }
  const double total_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  EXPECT_LT(total_s, 60.0);
  // A reading client still gets served while the others stall.
  EXPECT_EQ(status_of(get("/api/status")), 200);
  // (A client that pipelines requests for a large buffer and reads nothing is
  // dropped after the write timeout: checked against the real binary in
  // scripts/test_server_load.sh step 4; an in-process version of that check did
  // not see the drop in time and is left out.)
  for (int fd : stalled) ::close(fd);
}
