// Regression tests of issue 15 (items 11-14) against a real server on a free
// loopback port: slowloris clients are cut by the total request deadline and do
// not starve others, header count/bytes limits answer 431 without keeping
// memory, a closed SSE client is freed at once, pipelined requests are all
// answered in order, and the connection cap answers 503.
#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <thread>
#include <vector>

#include "rescuemap/server/http_server.hpp"
#include "rescuemap/server/http_target.hpp"

#include "raw_http.hpp"

using namespace rescuemap;
using namespace rescuemap::server;
using namespace std::chrono_literals;
using rescuemap::testing::connect_loopback;
using rescuemap::testing::raw_request;
using rescuemap::testing::read_some;
using rescuemap::testing::send_all;
using rescuemap::testing::status_of;

namespace {
namespace hardening {

using Clock = std::chrono::steady_clock;

class HardeningTest : public ::testing::Test {
 protected:
  void SetUp() override {
    PointCloud c;
    for (int i = 0; i < 100; ++i) c.points.emplace_back(static_cast<float>(i), 0.0f, 1.0f);
    PublishedScan r;
    map_.add_scan(r, c, Transform::Identity());
  }
  void TearDown() override {
    if (server_) server_->stop();
  }
  void start(HttpServerParams p = {}) {
    p.port = 0;
    server_ = std::make_unique<HttpServer>(map_, p);
    port_ = server_->start();
  }
  // Milliseconds for one GET /api/status on a fresh connection; -1 if it failed.
  double timed_status() {
    const auto t0 = Clock::now();
    const std::string r = raw_request(port_, "GET /api/status HTTP/1.1\r\nHost: x\r\nConnection: close\r\n\r\n", 5000ms);
    if (status_of(r) != 200) return -1.0;
    return std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
  }
  // Waits until `pred` holds, at most `limit`; true if it did.
  template <class Pred>
  bool eventually(Pred pred, std::chrono::milliseconds limit) {
    const auto end = Clock::now() + limit;
    while (Clock::now() < end) {
      if (pred()) return true;
      std::this_thread::sleep_for(5ms);
    }
    return pred();
  }

  LiveMap map_;
  std::unique_ptr<HttpServer> server_;
  int port_ = 0;
};

// Item 11. Clients that send one header line every 150 ms never trip a
// per-read timeout of 1 s; a total deadline of 1 s per request head cuts them,
// and meanwhile other clients are answered quickly.
TEST_F(HardeningTest, SlowlorisIsCutByTotalDeadlineAndDoesNotStarveOthers) {
  HttpServerParams p;
  p.request_timeout_s = 1.0;
  start(p);
  constexpr int kSlow = 64;
  std::vector<int> slow;
  for (int i = 0; i < kSlow; ++i) {
    const int fd = connect_loopback(port_);
    ASSERT_GE(fd, 0);
    send_all(fd, "GET /api/status HTTP/1.1\r\nHost: x\r\n");
    slow.push_back(fd);
  }
  const auto t0 = Clock::now();
  std::vector<double> lat;
  std::vector<bool> open(kSlow, true);
  std::vector<double> cut_at(kSlow, -1.0);
  int line = 0;
  while (Clock::now() - t0 < 2500ms) {
    for (int i = 0; i < kSlow; ++i) {
      if (!open[i]) continue;
      // The server answers a cut request with nothing: the socket becomes readable (EOF).
      pollfd pf{slow[i], POLLIN, 0};
      if (!send_all(slow[i], "X-Slow-" + std::to_string(line) + ": 1\r\n") || ::poll(&pf, 1, 0) > 0) {
        open[i] = false;
        cut_at[i] = std::chrono::duration<double>(Clock::now() - t0).count();
      }
    }
    ++line;
    lat.push_back(timed_status());
    std::this_thread::sleep_for(150ms);
  }
  for (int fd : slow) ::close(fd);
  for (int i = 0; i < kSlow; ++i) {
    EXPECT_FALSE(open[i]) << "slow client " << i << " still open after 2.5 s with a 1 s request deadline";
    EXPECT_LT(cut_at[i], 2.0) << "slow client " << i;
  }
  ASSERT_FALSE(lat.empty());
  EXPECT_EQ(std::count(lat.begin(), lat.end(), -1.0), 0) << "status failed while slow clients were connected";
  std::sort(lat.begin(), lat.end());
  // Loopback answers take ~1 ms; 200 ms leaves room for the sanitizers on a loaded machine.
  EXPECT_LT(lat.back(), 200.0) << "slowest /api/status during the slow clients";
  EXPECT_GE(server_->stats().timed_out, static_cast<std::uint64_t>(kSlow));
}

// Item 12: too many header fields, and too many header bytes, both get 431 and
// the connection closes; a sane request right after is answered.
TEST_F(HardeningTest, HeaderLimitsAnswer431) {
  HttpServerParams p;
  p.max_header_count = 50;
  p.max_header_bytes = 8192;
  start(p);
  std::string many = "GET /api/status HTTP/1.1\r\nHost: x\r\n";
  for (int i = 0; i < 60; ++i) many += "X-" + std::to_string(i) + ": 1\r\n";
  many += "\r\n";
  ASSERT_LT(many.size(), 8192u);  // within the byte limit: the count is what is refused
  EXPECT_EQ(status_of(raw_request(port_, many, 3000ms)), 431);
  const std::string big = "GET /api/status HTTP/1.1\r\nHost: x\r\nX-Big: " + std::string(9000, 'a') + "\r\n\r\n";
  EXPECT_EQ(status_of(raw_request(port_, big, 3000ms)), 431);
  const std::string long_uri = "GET /" + std::string(9000, 'a') + " HTTP/1.1\r\nHost: x\r\n\r\n";
  EXPECT_EQ(status_of(raw_request(port_, long_uri, 3000ms)), 414);
  std::string ok = "GET /api/status HTTP/1.1\r\nHost: x\r\n";
  for (int i = 0; i < 40; ++i) ok += "X-" + std::to_string(i) + ": 1\r\n";
  ok += "Connection: close\r\n\r\n";
  EXPECT_EQ(status_of(raw_request(port_, ok, 3000ms)), 200);
  EXPECT_EQ(server_->stats().header_too_large, 3u);
}

// Item 12: the field count is enforced while the head is parsed: field max + 1 is
// answered 431 at once, though the head is neither complete nor over the byte limit
// (a parser that stores every field first and counts after the head's end kept the
// connection, and stored ~900 fields of a bomb, until the request deadline).
TEST_F(HardeningTest, HeaderCountIsRefusedBeforeTheHeadEnds) {
  HttpServerParams p;
  p.max_header_count = 50;
  p.request_timeout_s = 10.0;
  start(p);
  std::string head = "GET /api/status HTTP/1.1\r\nHost: x\r\n";
  for (int i = 0; i < 80; ++i) head += "X-" + std::to_string(i) + ": 1\r\n";  // no blank line: not complete
  ASSERT_LT(head.size(), p.max_header_bytes);
  const int fd = connect_loopback(port_);
  ASSERT_GE(fd, 0);
  const auto t0 = Clock::now();
  ASSERT_TRUE(send_all(fd, head));
  const std::string answer = read_some(fd, 5000ms, "header fields");  // the end of the 431's body
  const double ms = std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
  ::close(fd);
  EXPECT_EQ(status_of(answer), 431) << answer;
  EXPECT_NE(answer.find("more than 50 header fields"), std::string::npos) << answer;
  EXPECT_LT(ms, 2000.0) << "the refusal waited for the head's end or a deadline";
  EXPECT_EQ(server_->stats().header_too_large, 1u);
  EXPECT_EQ(server_->stats().timed_out, 0u);
}

// Item 12: a head of a million header lines (~20 MB, the bomb) costs the
// server nothing lasting: it answers 431 after max_header_bytes and closes.
TEST_F(HardeningTest, HeaderBombIsRefusedWithoutMemoryGrowth) {
  start();
  const long rss0 = rescuemap::testing::rss_kb();
  std::string block;
  for (int i = 0; i < 10000; ++i) block += "X-Bomb-" + std::to_string(1000000 + i) + ": y\r\n";
  for (int k = 0; k < 4; ++k) {
    const int fd = connect_loopback(port_);
    ASSERT_GE(fd, 0);
    std::string answer;
    std::thread reader([&] { answer = read_some(fd, 5000ms, "\r\n\r\n"); });
    send_all(fd, "GET /api/status HTTP/1.1\r\nHost: x\r\n");
    std::size_t sent = 0;
    for (int i = 0; i < 100 && send_all(fd, block); ++i) sent += block.size();
    reader.join();
    ::close(fd);
    EXPECT_EQ(status_of(answer), 431) << "bomb " << k;
    // The server closes after its answer (and a short drain), so the ~20 MB head
    // is never sent whole; what was sent sits mostly in the kernel's socket buffers.
    EXPECT_LT(sent, 100 * block.size()) << "the server read the whole bomb";
  }
  const long rss1 = rescuemap::testing::rss_kb();
  EXPECT_LT(rss1 - rss0, 20 * 1024) << "RSS grew from " << rss0 << " kB to " << rss1 << " kB";
  EXPECT_GT(timed_status(), 0.0);
}

// Item 12, the pace bound: a refused bomb's connection is held unread for the linger
// time, so a client that loops bomb after bomb is held to one per linger time per
// connection (it looped ~350 bombs/s through a drained close, and its and the kernel's
// work cost the mapper 11-15 % of its pace); the fixed receive window bounds what it
// can push meanwhile.
TEST_F(HardeningTest, RefusedBombIsHeldUnreadUntilTheLingerEnds) {
  HttpServerParams p;
  p.write_timeout_s = 1.0;  // the linger time (min(1 s, write timeout))
  start(p);
  std::string block;
  for (int i = 0; i < 10000; ++i) block += "X-Bomb-" + std::to_string(1000000 + i) + ": y\r\n";
  const int fd = connect_loopback(port_);
  ASSERT_GE(fd, 0);
  int sndbuf = 64 << 10;  // the client's own buffer fixed, so that `sent` measures the server's window
  ::setsockopt(fd, SOL_SOCKET, SO_SNDBUF, &sndbuf, sizeof sndbuf);
  std::string answer;
  Clock::time_point answered{};
  std::thread reader([&] {
    answer = read_some(fd, 5000ms, "header fields");
    answered = Clock::now();
  });
  const auto t0 = Clock::now();
  send_all(fd, "GET /api/status HTTP/1.1\r\nHost: x\r\n");
  std::size_t sent = 0;
  for (int i = 0; i < 100 && send_all(fd, block); ++i) sent += block.size();
  const auto refused = Clock::now();  // the send failed: the server closed the connection
  reader.join();
  ::close(fd);
  EXPECT_EQ(status_of(answer), 431) << answer;
  EXPECT_GT(refused - answered, 500ms) << "the connection was closed right after the answer, not held";
  EXPECT_LT(refused - t0, 3000ms);
  EXPECT_LT(sent, std::size_t{1} << 20) << "the client pushed " << sent << " bytes before the close";
  EXPECT_EQ(server_->stats().timed_out, 0u) << "a held close counted as a request deadline";
  EXPECT_GT(timed_status(), 0.0);
}

// Item 13: a client that closes its event stream is freed at once, long before
// the next heartbeat (10 s here).
TEST_F(HardeningTest, ClosedEventStreamIsFreedAtOnce) {
  HttpServerParams p;
  p.heartbeat_s = 10.0;
  start(p);
  std::vector<int> fds;
  for (int i = 0; i < 20; ++i) {
    const int fd = connect_loopback(port_);
    send_all(fd, "GET /api/events?since=0 HTTP/1.1\r\nHost: x\r\n\r\n");
    EXPECT_NE(read_some(fd, 2000ms, "event: scan").find("event: scan"), std::string::npos);
    fds.push_back(fd);
  }
  EXPECT_EQ(server_->stats().open_streams, 20u);
  const auto t0 = Clock::now();
  for (int fd : fds) ::close(fd);
  EXPECT_TRUE(eventually([&] { return server_->stats().open_connections == 0; }, 2000ms))
      << server_->stats().open_connections << " connections still open";
  EXPECT_LT(Clock::now() - t0, 500ms);
  EXPECT_EQ(server_->stats().open_streams, 0u);
}

// Item 14: pipelined requests are answered, all of them, in order, and the
// connection stays usable (no 5 s stall).
TEST_F(HardeningTest, PipelinedRequestsAreAllAnswered) {
  start();
  const int fd = connect_loopback(port_);
  ASSERT_GE(fd, 0);
  const auto t0 = Clock::now();
  send_all(fd,
           "GET /api/status HTTP/1.1\r\nHost: x\r\n\r\n"
           "GET /api/scans/0/points?stride=50 HTTP/1.1\r\nHost: x\r\n\r\n"
           "GET /api/nothing HTTP/1.1\r\nHost: x\r\n\r\n");
  std::string r;
  while (Clock::now() - t0 < 3000ms && r.find("not found") == std::string::npos) r += read_some(fd, 100ms);
  EXPECT_LT(Clock::now() - t0, 1000ms);
  const auto first = r.find("HTTP/1.1 200"), second = r.find("X-Point-Count: 2"), third = r.find("HTTP/1.1 404");
  ASSERT_NE(first, std::string::npos) << r;
  ASSERT_NE(second, std::string::npos) << r;
  ASSERT_NE(third, std::string::npos) << r;
  EXPECT_LT(first, second);
  EXPECT_LT(second, third);
  // And the same connection takes one more.
  send_all(fd, "GET /api/trajectory HTTP/1.1\r\nHost: x\r\n\r\n");
  EXPECT_NE(read_some(fd, 2000ms, "]}").find("\"poses\""), std::string::npos);
  ::close(fd);
}

// Connections beyond max_connections get a quick 503 instead of waiting, and
// the server is usable again once they go.
TEST_F(HardeningTest, ConnectionCapAnswers503) {
  HttpServerParams p;
  p.max_connections = 8;
  start(p);
  std::vector<int> held;
  for (int i = 0; i < 8; ++i) held.push_back(connect_loopback(port_));
  ASSERT_TRUE(eventually([&] { return server_->stats().open_connections == 8; }, 2000ms));
  EXPECT_EQ(status_of(raw_request(port_, "GET /api/status HTTP/1.1\r\nHost: x\r\n\r\n", 2000ms)), 503);
  for (int fd : held) ::close(fd);
  ASSERT_TRUE(eventually([&] { return server_->stats().open_connections == 0; }, 2000ms));
  EXPECT_GT(timed_status(), 0.0);
  EXPECT_GE(server_->stats().refused, 1u);
}

TEST_F(HardeningTest, OnlyGetAndHead) {
  start();
  const std::string post = raw_request(port_, "POST /api/status HTTP/1.1\r\nHost: x\r\nConnection: close\r\n\r\n");
  EXPECT_EQ(status_of(post), 405);
  EXPECT_NE(post.find("Allow: GET, HEAD"), std::string::npos);
  const std::string head = raw_request(port_, "HEAD /api/scans/0/points HTTP/1.1\r\nHost: x\r\nConnection: close\r\n\r\n");
  EXPECT_EQ(status_of(head), 200);
  EXPECT_NE(head.find("Content-Length: 1200"), std::string::npos) << head;
  EXPECT_EQ(head.size(), head.find("\r\n\r\n") + 4) << "HEAD answer has a body";
}

TEST(HttpTarget, DecodesPathAndQuery) {
  const auto t = parse_target("/a%20b/c?stride=4&token=ab%2Bc&x&since=1+2");
  ASSERT_TRUE(t);
  EXPECT_EQ(t->path, "/a b/c");
  EXPECT_EQ(t->get("stride"), "4");
  EXPECT_EQ(t->get("token"), "ab+c");
  EXPECT_EQ(t->get("since"), "1 2");
  EXPECT_TRUE(t->has("x"));
  EXPECT_FALSE(t->has("y"));
  EXPECT_FALSE(parse_target("/%zz"));
  EXPECT_FALSE(parse_target("/a%4"));
  EXPECT_FALSE(parse_target("/a?b=%"));
  EXPECT_FALSE(parse_target("http://x/"));
  EXPECT_FALSE(is_safe_path(parse_target("/assets/%2e%2e/x")->path));
  EXPECT_FALSE(is_safe_path(parse_target("/%00")->path));
  EXPECT_TRUE(is_safe_path("/assets/app.js"));
}

}  // namespace hardening
}  // namespace
