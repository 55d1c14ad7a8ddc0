#pragma once
// The HTTP side of `rescuemap serve`: the viewer's static files, the JSON API
// and the Server-Sent Events channel of /work/prompts/api.md (docs/server.md).
// Built on Debian's cpp-httplib 0.11 (one thread per connection from a fixed
// pool); httplib is confined to http_server.cpp.

#include <cstdint>
#include <filesystem>
#include <memory>
#include <string>

#include "rescuemap/server/live_map.hpp"

namespace rescuemap::server {

struct HttpServerParams {
  std::string listen = "127.0.0.1";  // address to bind; anything but loopback needs a token
  int port = 8080;                   // [0, 65535]; 0 = any free port (see HttpServer::port())
  std::string token;                 // access token; empty = none (only allowed on loopback)
  std::filesystem::path web_root;    // viewer files (index.html, assets/); empty = built-in page
  int threads = 96;                  // connection threads [4, 1024]: each keep-alive or SSE client holds one
  double read_timeout_s = 5.0;       // a client that sends nothing is dropped after this [0.1, 300]
  double write_timeout_s = 5.0;      // a client that reads nothing is dropped after this [0.1, 300]
  double heartbeat_s = 10.0;         // SSE ": ping" interval [0.1, 300]
  std::size_t sse_batch = 64;        // events written per SSE wake-up [1, 100000]
  void validate() const;             // also: non-loopback listen without token is refused
};

// True for 127.0.0.0/8, ::1 and "localhost".
bool is_loopback_address(const std::string& address);
// A fresh random access token (32 hex digits from std::random_device).
std::string generate_token();

class HttpServer {
 public:
  HttpServer(LiveMap& map, HttpServerParams params);
  ~HttpServer();  // stops if still running
  HttpServer(const HttpServer&) = delete;
  HttpServer& operator=(const HttpServer&) = delete;

  // Binds and starts serving on a background thread. Throws std::runtime_error
  // if the address/port cannot be bound. Returns the bound port.
  int start();
  // Stops accepting, ends SSE streams, joins the threads. Idempotent.
  void stop();
  int port() const;
  std::string url() const;  // http://ADDR:PORT/ (with ?token=... when a token is set)

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace rescuemap::server
