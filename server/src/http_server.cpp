#include "rescuemap/server/http_server.hpp"

#include <algorithm>
#include <charconv>
#include <chrono>
#include <random>
#include <stdexcept>
#include <thread>

#include <fmt/core.h>
#include <httplib.h>

#include "rescuemap/core/error.hpp"

namespace rescuemap::server {

void HttpServerParams::validate() const {
  require_in_range("port", port, 0, 65535);
  require_in_range("threads", threads, 4, 1024);
  require_in_range("read_timeout_s", read_timeout_s, 0.1, 300.0);
  require_in_range("write_timeout_s", write_timeout_s, 0.1, 300.0);
  require_in_range("heartbeat_s", heartbeat_s, 0.1, 300.0);
  require_in_range("sse_batch", static_cast<double>(sse_batch), 1, 100000);
  if (listen.empty()) throw InvalidArgument("listen address is empty");
  if (!is_loopback_address(listen) && token.empty())
    throw InvalidArgument(fmt::format("listen = {} is not loopback: an access token is required", listen));
  if (!web_root.empty() && !std::filesystem::is_directory(web_root))
    throw InvalidArgument(fmt::format("web_root = {} is not a directory", web_root.string()));
}

bool is_loopback_address(const std::string& a) {
  return a == "localhost" || a == "::1" || a == "[::1]" || a.rfind("127.", 0) == 0;
}

std::string generate_token() {
  std::random_device rd;
  std::string t;
  for (int i = 0; i < 4; ++i) t += fmt::format("{:08x}", rd());
  return t;
}

namespace {

// Compares in time independent of where the strings differ (the token is a secret).
bool constant_time_equal(const std::string& a, const std::string& b) {
  if (a.size() != b.size()) return false;
  unsigned char diff = 0;
  for (std::size_t i = 0; i < a.size(); ++i) diff |= static_cast<unsigned char>(a[i] ^ b[i]);
  return diff == 0;
}

// Parses a non-negative decimal integer, the whole string, without overflow.
std::optional<std::uint64_t> parse_u64(const std::string& s) {
  if (s.empty() || s.size() > 19) return std::nullopt;
  std::uint64_t v = 0;
  const auto [ptr, ec] = std::from_chars(s.data(), s.data() + s.size(), v);
  if (ec != std::errc() || ptr != s.data() + s.size()) return std::nullopt;
  return v;
}

// Rejects "..", NUL and backslashes anywhere in the (decoded) path: the static
// file handler must never leave the web root.
bool is_safe_path(const std::string& path) {
  if (path.empty() || path.front() != '/') return false;
  if (path.find('\0') != std::string::npos || path.find('\\') != std::string::npos) return false;
  std::size_t start = 1;
  while (start <= path.size()) {
    std::size_t end = path.find('/', start);
    if (end == std::string::npos) end = path.size();
    if (path.compare(start, end - start, "..") == 0) return false;
    start = end + 1;
  }
  return true;
}

void set_text(httplib::Response& res, int status, const std::string& message) {
  res.status = status;
  res.set_content(fmt::format("{{\"error\":\"{}\"}}\n", message), "application/json");
}

constexpr const char* kBuiltinPage = R"(<!doctype html>
<html><head><meta charset="utf-8"><title>rescuemap</title></head>
<body><h1>rescuemap serve</h1>
<p>The browser viewer is not built (web/dist is missing; see web/README or pass --web-root).
The live map API is up: <a href="api/status">api/status</a>, <a href="api/scans">api/scans</a>,
<a href="api/trajectory">api/trajectory</a>, api/events (Server-Sent Events).</p></body></html>
)";

std::string sse_frame(const MapEvent& e) {
  return fmt::format("id: {}\nevent: {}\ndata: {}\n\n", e.seq, event_name(e.type), *e.data);
}

}  // namespace

struct HttpServer::Impl {
  LiveMap& map;
  HttpServerParams params;
  httplib::Server svr;
  std::thread thread;
  int bound_port = -1;
  bool running = false;

  Impl(LiveMap& m, HttpServerParams p) : map(m), params(std::move(p)) {}

  bool authorised(const httplib::Request& req) const {
    if (params.token.empty()) return true;
    const std::string auth = req.get_header_value("Authorization");
    const std::string prefix = "Bearer ";
    if (auth.size() > prefix.size() && auth.compare(0, prefix.size(), prefix) == 0 &&
        constant_time_equal(auth.substr(prefix.size()), params.token))
      return true;
    return req.has_param("token") && constant_time_equal(req.get_param_value("token"), params.token);
  }

  void events(const httplib::Request& req, httplib::Response& res) {
    std::string since_text;
    if (req.has_param("since"))
      since_text = req.get_param_value("since");
    else if (req.has_header("Last-Event-ID"))
      since_text = req.get_header_value("Last-Event-ID");
    std::uint64_t since = 0;
    if (!since_text.empty()) {
      const auto v = parse_u64(since_text);
      if (!v) return set_text(res, 400, "since / Last-Event-ID must be a non-negative integer");
      since = *v;
    }
    // A client that saw ids from another server run (higher than ours) starts over.
    if (since > map.seq()) since = 0;

    struct State {
      std::uint64_t cursor;
      std::chrono::steady_clock::time_point last_write;
      bool greeted = false;
    };
    auto state = std::make_shared<State>(State{since, std::chrono::steady_clock::now()});
    res.set_header("Cache-Control", "no-cache");
    res.set_header("X-Accel-Buffering", "no");
    const auto heartbeat = std::chrono::duration<double>(params.heartbeat_s);
    const auto wait = std::chrono::milliseconds(
        std::clamp<long>(static_cast<long>(params.heartbeat_s * 1000.0), 50, 500));
    const std::size_t batch_max = params.sse_batch;
    LiveMap* live = &map;
    res.set_chunked_content_provider(
        "text/event-stream", [state, heartbeat, wait, batch_max, live](std::size_t, httplib::DataSink& sink) {
          const auto now = std::chrono::steady_clock::now();
          if (!state->greeted) {
            // Reconnect delay for EventSource, and an early first byte so
            // proxies and the browser see the stream open.
            state->greeted = true;
            state->last_write = now;
            return sink.write("retry: 2000\n\n", 13);
          }
          // The only per-client buffer: one bounded batch. A client that does
          // not read blocks this write until the write timeout, then is dropped.
          EventBatch batch = live->events_after(state->cursor, batch_max, wait);
          if (batch.closed) {
            sink.done();
            return true;
          }
          if (!batch.events.empty()) {
            std::string out;
            for (const MapEvent& e : batch.events) out += sse_frame(e);
            if (!sink.write(out.data(), out.size())) return false;
            state->cursor = batch.events.back().seq;
            state->last_write = std::chrono::steady_clock::now();
          } else {
            // Superseded events between cursor and last_seq need not be sent.
            state->cursor = std::max(state->cursor, batch.last_seq);
            if (std::chrono::steady_clock::now() - state->last_write >= heartbeat) {
              if (!sink.write(": ping\n\n", 8)) return false;
              state->last_write = std::chrono::steady_clock::now();
            }
          }
          return true;
        });
  }

  void install_routes() {
    svr.new_task_queue = [n = static_cast<std::size_t>(params.threads)] { return new httplib::ThreadPool(n); };
    const auto to_us = [](double s) { return static_cast<time_t>(s * 1e6); };
    svr.set_read_timeout(to_us(params.read_timeout_s) / 1000000, to_us(params.read_timeout_s) % 1000000);
    svr.set_write_timeout(to_us(params.write_timeout_s) / 1000000, to_us(params.write_timeout_s) % 1000000);
    // httplib checks writability with select() and then calls a blocking send():
    // a client that stops reading mid-response would block that send forever.
    // SO_SNDTIMEO on the listening socket (accepted sockets inherit it on Linux)
    // bounds every send by the write timeout, so such a client is dropped.
    svr.set_socket_options([wt = params.write_timeout_s](socket_t sock) {
      int yes = 1;
      ::setsockopt(sock, SOL_SOCKET, SO_REUSEADDR, &yes, sizeof yes);
      timeval tv{};
      tv.tv_sec = static_cast<time_t>(wt);
      tv.tv_usec = static_cast<suseconds_t>((wt - static_cast<double>(tv.tv_sec)) * 1e6);
      ::setsockopt(sock, SOL_SOCKET, SO_SNDTIMEO, &tv, sizeof tv);
    });
    svr.set_keep_alive_timeout(5);
    svr.set_keep_alive_max_count(1000);
    svr.set_payload_max_length(64 * 1024);  // the API takes no request bodies

    svr.set_pre_routing_handler([this](const httplib::Request& req, httplib::Response& res) {
      if (!is_safe_path(req.path)) {
        set_text(res, 400, "bad path");
        return httplib::Server::HandlerResponse::Handled;
      }
      if (!authorised(req)) {
        res.set_header("WWW-Authenticate", "Bearer realm=\"rescuemap\"");
        set_text(res, 401, "missing or wrong access token (Authorization: Bearer TOKEN or ?token=TOKEN)");
        return httplib::Server::HandlerResponse::Handled;
      }
      return httplib::Server::HandlerResponse::Unhandled;
    });
    svr.set_error_handler([](const httplib::Request&, httplib::Response& res) {
      if (!res.body.empty()) return;
      const char* what = res.status == 404 ? "not found" : res.status == 400 ? "bad request" : "error";
      set_text(res, res.status, what);
    });
    svr.set_exception_handler([](const httplib::Request&, httplib::Response& res, std::exception_ptr ep) {
      std::string what = "internal error";
      try {
        if (ep) std::rethrow_exception(ep);
      } catch (const std::exception& e) {
        what = e.what();
      } catch (...) {
      }
      set_text(res, 500, what);
    });

    const auto json_route = [this](const char* path, std::string (LiveMap::*get)() const) {
      svr.Get(path, [this, get](const httplib::Request&, httplib::Response& res) {
        res.set_header("Cache-Control", "no-store");
        res.set_content((map.*get)(), "application/json");
      });
    };
    json_route("/api/status", &LiveMap::status_json);
    json_route("/api/scans", &LiveMap::scans_json);
    json_route("/api/trajectory", &LiveMap::trajectory_json);
    svr.Get(R"(/api/scans/(\d{1,19})/points)", [this](const httplib::Request& req, httplib::Response& res) {
      const auto index = parse_u64(req.matches[1]);
      std::uint64_t stride = 1;
      if (req.has_param("stride")) {
        const auto s = parse_u64(req.get_param_value("stride"));
        if (!s || *s < 1 || *s > 1000000) return set_text(res, 400, "stride must be an integer in [1, 1000000]");
        stride = *s;
      }
      std::optional<PointBuffer> buf;
      if (index) buf = map.points(static_cast<std::size_t>(*index), static_cast<std::size_t>(stride));
      if (!buf) return set_text(res, 404, "no such scan");
      res.set_header("X-Point-Count", std::to_string(buf->count));
      res.set_header("Cache-Control", "no-store");
      res.set_content(std::move(buf->bytes), "application/octet-stream");
    });
    svr.Get("/api/events", [this](const httplib::Request& req, httplib::Response& res) { events(req, res); });

    if (!params.web_root.empty()) {
      svr.set_mount_point("/", params.web_root.string());
    } else {
      svr.Get("/", [](const httplib::Request&, httplib::Response& res) { res.set_content(kBuiltinPage, "text/html"); });
    }
  }
};

HttpServer::HttpServer(LiveMap& map, HttpServerParams params) {
  params.validate();
  impl_ = std::make_unique<Impl>(map, std::move(params));
  impl_->install_routes();
}

HttpServer::~HttpServer() { stop(); }

int HttpServer::start() {
  if (impl_->running) return impl_->bound_port;
  const auto& p = impl_->params;
  std::string host = p.listen == "[::1]" ? "::1" : p.listen;
  if (p.port == 0) {
    impl_->bound_port = impl_->svr.bind_to_any_port(host);
    if (impl_->bound_port < 0) throw std::runtime_error(fmt::format("cannot bind {} (any port)", p.listen));
  } else {
    if (!impl_->svr.bind_to_port(host, p.port))
      throw std::runtime_error(fmt::format("cannot bind {}:{} (in use, or not an address of this machine)",
                                           p.listen, p.port));
    impl_->bound_port = p.port;
  }
  impl_->running = true;
  impl_->thread = std::thread([this] { impl_->svr.listen_after_bind(); });
  return impl_->bound_port;
}

void HttpServer::stop() {
  if (!impl_ || !impl_->running) return;
  impl_->svr.stop();
  if (impl_->thread.joinable()) impl_->thread.join();
  impl_->running = false;
}

int HttpServer::port() const { return impl_->bound_port; }

std::string HttpServer::url() const {
  const auto& p = impl_->params;
  const bool v6 = p.listen.find(':') != std::string::npos && p.listen.front() != '[';
  std::string u = fmt::format("http://{}:{}/", v6 ? fmt::format("[{}]", p.listen) : p.listen, impl_->bound_port);
  if (!p.token.empty()) u += fmt::format("?token={}", p.token);
  return u;
}

}  // namespace rescuemap::server
