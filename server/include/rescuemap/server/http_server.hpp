#pragma once
// The HTTP side of `rescuemap serve`: the viewer's static files, the JSON API
// and the Server-Sent Events channel specified in docs/api.md (design:
// docs/server.md). Event-driven, on Boost.Beast / Boost.Asio (Debian
// libboost-dev): a connection costs a socket, a bounded buffer and a timer, not
// a thread, so slow or idle clients cannot starve the others. Beast and Asio
// are confined to http_server.cpp.

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "rescuemap/server/live_map.hpp"
#include "rescuemap/server/live_terrain.hpp"

namespace rescuemap::server {

struct HttpServerParams {
  std::string listen = "127.0.0.1";  // address to bind; anything but loopback needs a token
  int port = 8080;                   // [0, 65535]; 0 = any free port (see HttpServer::port())
  std::string token;                 // access token; empty = none (only allowed on loopback)
  std::filesystem::path web_root;    // viewer files (index.html, assets/); empty = built-in page
  int io_threads = 2;                // threads running the event loop [1, 64]
  // Niceness added to the event-loop threads (Linux per-thread priority, [0, 19]): on a
  // robot's few cores the mapper of the same process keeps the CPU when clients (or an
  // attacker) keep the server busy; mapping never waits on a client (docs/server.md).
  // 19, the lowest: CFS weighs nice 10 at about a tenth of nice 0, so two HTTP threads
  // busy with SSE churn could still take ~10 % of a 2-core robot computer from a mapper
  // at full load (the whole budget); at 19 (weight 15 of 1024) about 1.5 %. A
  // woken thread still runs at once, so short API answers keep their latency.
  int io_nice = 19;
  int max_connections = 1024;        // open connections at once [8, 100000]; more get 503 and are closed
  // Total time a client has to deliver one whole request head, counted from the
  // moment the server is ready for it (accept, or the end of the previous
  // response): idle keep-alive and slowloris clients alike are cut when it ends,
  // however often they send a byte [0.1, 300].
  double request_timeout_s = 5.0;
  double write_timeout_s = 5.0;            // total time for writing one response or one SSE batch [0.1, 300]
  std::size_t max_header_bytes = 16384;    // request line + headers; more gets 431 [1024, 1 MiB]
  std::size_t max_header_count = 100;      // header fields per request; more gets 431 [8, 10000]
  std::size_t max_requests_per_connection = 1000;  // then the connection closes [1, 1e6]
  double heartbeat_s = 10.0;               // SSE ": ping" interval [0.1, 300]
  double sse_poll_s = 0.05;                // how often an idle SSE stream looks for new events [0.005, 1]
  std::size_t sse_batch = 64;              // events written per SSE write [1, 100000]
  void validate() const;                   // also: non-loopback listen without token is refused
};

// True for 127.0.0.0/8, ::1 and "localhost".
bool is_loopback_address(const std::string& address);
// A fresh random access token (32 hex digits from std::random_device).
std::string generate_token();

// One entry of the route table, as docs/api.md lists it ("GET", "/api/scans/{index}/points").
struct HttpRoute {
  std::string method;
  std::string path;
};

// Counters of the running server (tests and the load script read them).
struct HttpServerStats {
  std::size_t open_connections = 0;  // sockets currently held
  std::size_t open_streams = 0;      // of those, SSE streams
  std::uint64_t accepted = 0;        // connections accepted since start
  std::uint64_t refused = 0;         // connections refused because max_connections were open
  std::uint64_t requests = 0;        // requests answered (any status)
  std::uint64_t timed_out = 0;       // connections cut by the request or write deadline
  std::uint64_t header_too_large = 0;  // requests answered 431
};

class HttpServer {
 public:
  // terrain may be null: GET /api/terrain is then 404 ("terrain layer off").
  HttpServer(LiveMap& map, HttpServerParams params, LiveTerrain* terrain = nullptr);
  ~HttpServer();  // stops if still running
  HttpServer(const HttpServer&) = delete;
  HttpServer& operator=(const HttpServer&) = delete;

  // Binds and starts serving on background threads. Throws std::runtime_error
  // if the address/port cannot be bound. Returns the bound port.
  int start();
  // Stops accepting, closes every connection (SSE streams included), joins the
  // threads. Idempotent.
  void stop();
  int port() const;
  std::string url() const;  // http://ADDR:PORT/ (with ?token=... when a token is set)
  HttpServerStats stats() const;

  // Every route the server answers, in the order docs/api.md lists them.
  static std::vector<HttpRoute> routes();

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace rescuemap::server
