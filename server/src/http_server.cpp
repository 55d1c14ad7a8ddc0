// The event-driven HTTP/1.1 server of `rescuemap serve` (docs/server.md, "Why
// Boost.Beast"; the contract: docs/api.md). One Session per connection, run on a
// strand of a small io_context pool. A Session reads one request head at a
// time with Beast's parser under a *total* deadline (not a per-read timeout),
// answers it, and reads the next one from the same buffer (pipelining). An SSE
// stream polls the LiveMap's event log and keeps a read pending on its socket,
// so a client that closes is noticed at once, not at the next heartbeat.
#include "rescuemap/server/http_server.hpp"

#include <sys/resource.h>
#include <sys/syscall.h>
#include <unistd.h>

#include <cerrno>

#include <algorithm>
#include <atomic>
#include <charconv>
#include <chrono>
#include <fstream>
#include <mutex>
#include <optional>
#include <random>
#include <sstream>
#include <stdexcept>
#include <thread>
#include <unordered_map>

#include <boost/asio.hpp>
#include <boost/beast/core.hpp>
#include <boost/beast/http.hpp>
#include <fmt/core.h>

#include "rescuemap/core/error.hpp"
#include "rescuemap/server/http_target.hpp"

namespace rescuemap::server {

namespace net = boost::asio;
namespace beast = boost::beast;
namespace http = beast::http;
using tcp = net::ip::tcp;
using Clock = std::chrono::steady_clock;

namespace {
// Linux: PRIO_PROCESS with a thread id sets that thread's niceness only. Raising one's own
// niceness needs no privilege, so a failure (another OS) only leaves the default priority.
void lower_this_thread_priority(int nice) {
  if (nice <= 0) return;
  const auto tid = static_cast<id_t>(::syscall(SYS_gettid));
  errno = 0;
  const int now = ::getpriority(PRIO_PROCESS, tid);
  if (errno == 0) ::setpriority(PRIO_PROCESS, tid, std::min(19, now + nice));
}
}  // namespace

void HttpServerParams::validate() const {
  require_in_range("port", port, 0, 65535);
  require_in_range("io_threads", io_threads, 1, 64);
  require_in_range("io_nice", io_nice, 0, 19);
  require_in_range("max_connections", max_connections, 8, 100000);
  require_in_range("request_timeout_s", request_timeout_s, 0.1, 300.0);
  require_in_range("write_timeout_s", write_timeout_s, 0.1, 300.0);
  require_in_range("max_header_bytes", static_cast<double>(max_header_bytes), 1024, 1 << 20);
  require_in_range("max_header_count", static_cast<double>(max_header_count), 8, 10000);
  require_in_range("max_requests_per_connection", static_cast<double>(max_requests_per_connection), 1, 1e6);
  require_in_range("heartbeat_s", heartbeat_s, 0.1, 300.0);
  require_in_range("sse_poll_s", sse_poll_s, 0.005, 1.0);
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

std::vector<HttpRoute> HttpServer::routes() {
  // The order and spelling of docs/api.md's route table (tests/server/test_api_doc.cpp).
  return {{"GET", "/api/status"},
          {"GET", "/api/scans"},
          {"GET", "/api/scans/{index}/points"},
          {"GET", "/api/trajectory"},
          {"GET", "/api/terrain"},
          {"GET", "/api/events"},
          {"GET", "/{file}"}};
}

namespace {

// Compares in time independent of where the strings differ (the token is a secret).
bool constant_time_equal(std::string_view a, std::string_view b) {
  if (a.size() != b.size()) return false;
  unsigned char diff = 0;
  for (std::size_t i = 0; i < a.size(); ++i) diff |= static_cast<unsigned char>(a[i] ^ b[i]);
  return diff == 0;
}

// Parses a non-negative decimal integer, the whole string, without overflow.
std::optional<std::uint64_t> parse_u64(std::string_view s) {
  if (s.empty() || s.size() > 19) return std::nullopt;
  std::uint64_t v = 0;
  const auto [ptr, ec] = std::from_chars(s.data(), s.data() + s.size(), v);
  if (ec != std::errc() || ptr != s.data() + s.size()) return std::nullopt;
  return v;
}

constexpr const char* kBuiltinPage = R"(<!doctype html>
<html><head><meta charset="utf-8"><title>rescuemap</title></head>
<body><h1>rescuemap serve</h1>
<p>The browser viewer is not built (web/dist is missing; see web/README or pass --web-root).
The live map API is up: <a href="api/status">api/status</a>, <a href="api/scans">api/scans</a>,
<a href="api/trajectory">api/trajectory</a>, api/events (Server-Sent Events).</p></body></html>
)";

const char* mime_type(const std::filesystem::path& p) {
  const std::string e = p.extension().string();
  if (e == ".html" || e == ".htm") return "text/html";
  if (e == ".js" || e == ".mjs") return "text/javascript";
  if (e == ".css") return "text/css";
  if (e == ".json" || e == ".map") return "application/json";
  if (e == ".svg") return "image/svg+xml";
  if (e == ".png") return "image/png";
  if (e == ".jpg" || e == ".jpeg") return "image/jpeg";
  if (e == ".ico") return "image/x-icon";
  if (e == ".wasm") return "application/wasm";
  if (e == ".txt") return "text/plain";
  return "application/octet-stream";
}

std::string sse_frame(const MapEvent& e) {
  return fmt::format("id: {}\nevent: {}\ndata: {}\n\n", e.seq, event_name(e.type), *e.data);
}

// One HTTP/1.1 chunk of the event stream's chunked body.
std::string chunk(const std::string& payload) { return fmt::format("{:x}\r\n{}\r\n", payload.size(), payload); }

// Beast's request parser with the header-field count enforced while parsing: the
// stock parser stores every field of the head (a 16 KiB head of short lines is ~900
// inserts into its field index, most of a header bomb's CPU) before the count could be
// checked. This one refuses field max + 1 and stores nothing after it.
class CountingRequestParser final : public http::request_parser<http::empty_body> {
 public:
  explicit CountingRequestParser(std::size_t max_fields) : max_fields_(max_fields) {}
  bool too_many_fields() const { return too_many_; }

 private:
  void on_field_impl(http::field name, beast::string_view name_string, beast::string_view value,
                     beast::error_code& ec) override {
    if (++fields_ > max_fields_) {
      too_many_ = true;
      ec = http::error::header_limit;
      return;
    }
    get().insert(name, name_string, value);
  }
  std::size_t max_fields_;
  std::size_t fields_ = 0;
  bool too_many_ = false;
};

// What a handler answers: a complete response, or "start an event stream".
struct Reply {
  http::status status = http::status::ok;
  std::string content_type = "application/json";
  std::string body;
  std::vector<std::pair<std::string, std::string>> headers;
  bool stream = false;            // GET /api/events: the Session switches to SSE
  std::uint64_t stream_since = 0;
};

Reply error_reply(http::status status, std::string_view message) {
  Reply r;
  r.status = status;
  r.body = fmt::format("{{\"error\":\"{}\"}}\n", message);
  return r;
}

}  // namespace

struct HttpServer::Impl {
  LiveMap& map;
  LiveTerrain* terrain = nullptr;  // GET /api/terrain; null = the layer is off
  HttpServerParams params;
  // Declared before the io_context: sessions whose handlers are still queued
  // when it is destroyed (after stop()) update these in their destructors.
  struct Session;
  std::mutex sessions_mutex;
  std::unordered_map<Session*, std::weak_ptr<Session>> sessions;  // every open session, for stop()
  std::atomic<std::size_t> open_connections{0}, open_streams{0};
  std::atomic<std::uint64_t> accepted{0}, refused{0}, requests{0}, timed_out{0}, header_too_large{0};
  std::atomic<bool> stopping{false};
  net::io_context ioc;
  tcp::acceptor acceptor{ioc};
  net::steady_timer accept_retry{ioc};
  std::vector<std::thread> threads;
  int bound_port = -1;
  bool running = false;

  Impl(LiveMap& m, HttpServerParams p, LiveTerrain* t) : map(m), terrain(t), params(std::move(p)) {}

  bool authorised(const http::request_header<>& req, const HttpTarget& t) const {
    if (params.token.empty()) return true;
    const auto auth = req[http::field::authorization];
    constexpr std::string_view prefix = "Bearer ";
    if (auth.size() > prefix.size() && auth.substr(0, prefix.size()) == prefix &&
        constant_time_equal(std::string_view(auth.data() + prefix.size(), auth.size() - prefix.size()), params.token))
      return true;
    const auto q = t.get("token");
    return q && constant_time_equal(*q, params.token);
  }

  Reply static_file(const std::string& path) const {
    if (params.web_root.empty()) {
      if (path != "/") return error_reply(http::status::not_found, "not found");
      Reply r;
      r.content_type = "text/html";
      r.body = kBuiltinPage;
      return r;
    }
    // The path is decoded and free of "..", NUL and backslashes (is_safe_path).
    std::filesystem::path f = params.web_root / std::filesystem::path(path).relative_path();
    std::error_code ec;
    if (std::filesystem::is_directory(f, ec)) f /= "index.html";
    if (!std::filesystem::is_regular_file(f, ec)) return error_reply(http::status::not_found, "not found");
    std::ifstream in(f, std::ios::binary);
    std::ostringstream ss;
    ss << in.rdbuf();
    if (!in && !in.eof()) return error_reply(http::status::internal_server_error, "cannot read file");
    Reply r;
    r.content_type = mime_type(f);
    r.body = ss.str();
    return r;
  }

  // Routes one request head (docs/api.md). Runs on the connection's strand.
  Reply handle(const http::request_header<>& req) {
    if (req.method() != http::verb::get && req.method() != http::verb::head) {
      Reply r = error_reply(http::status::method_not_allowed, "only GET and HEAD are served");
      r.headers.emplace_back("Allow", "GET, HEAD");
      return r;
    }
    const auto target = parse_target(std::string_view(req.target().data(), req.target().size()));
    if (!target || !is_safe_path(target->path)) return error_reply(http::status::bad_request, "bad path");
    if (!authorised(req, *target)) {
      Reply r = error_reply(http::status::unauthorized,
                            "missing or wrong access token (Authorization: Bearer TOKEN or ?token=TOKEN)");
      r.headers.emplace_back("WWW-Authenticate", "Bearer realm=\"rescuemap\"");
      return r;
    }
    const std::string& path = target->path;
    const auto json = [](std::string body) {
      Reply r;
      r.body = std::move(body);
      r.headers.emplace_back("Cache-Control", "no-store");
      return r;
    };
    if (path == "/api/status") return json(map.status_json());
    if (path == "/api/scans") return json(map.scans_json());
    if (path == "/api/trajectory") return json(map.trajectory_json());
    if (path == "/api/terrain") {
      if (!terrain) return error_reply(http::status::not_found, "terrain layer off (serve --no-terrain)");
      return json(terrain->json());
    }
    if (path == "/api/events") return events(req, *target);
    constexpr std::string_view scans_prefix = "/api/scans/", points_suffix = "/points";
    if (path.size() > scans_prefix.size() + points_suffix.size() && path.rfind(scans_prefix, 0) == 0 &&
        path.compare(path.size() - points_suffix.size(), points_suffix.size(), points_suffix) == 0) {
      const std::string_view digits(path.data() + scans_prefix.size(),
                                    path.size() - scans_prefix.size() - points_suffix.size());
      if (std::all_of(digits.begin(), digits.end(), [](char c) { return c >= '0' && c <= '9'; }))
        return points(digits, *target);
    }
    if (path.rfind("/api/", 0) == 0 || path == "/api") return error_reply(http::status::not_found, "not found");
    return static_file(path);
  }

  Reply points(std::string_view digits, const HttpTarget& t) const {
    std::uint64_t stride = 1;
    if (const auto s_text = t.get("stride")) {
      const auto s = parse_u64(*s_text);
      if (!s || *s < 1 || *s > 1000000) return error_reply(http::status::bad_request, "stride must be an integer in [1, 1000000]");
      stride = *s;
    }
    const auto index = parse_u64(digits);
    std::optional<PointBuffer> buf;
    if (index) buf = map.points(static_cast<std::size_t>(*index), static_cast<std::size_t>(stride));
    if (!buf) return error_reply(http::status::not_found, "no such scan");
    Reply r;
    r.content_type = "application/octet-stream";
    r.headers.emplace_back("X-Point-Count", std::to_string(buf->count));
    r.headers.emplace_back("Cache-Control", "no-store");
    r.body = std::move(buf->bytes);
    return r;
  }

  Reply events(const http::request_header<>& req, const HttpTarget& t) const {
    std::string since_text;
    if (const auto s = t.get("since"))
      since_text = *s;
    else if (req.count("Last-Event-ID"))
      since_text = std::string(req["Last-Event-ID"]);
    std::uint64_t since = 0;
    if (!since_text.empty()) {
      const auto v = parse_u64(since_text);
      if (!v) return error_reply(http::status::bad_request, "since / Last-Event-ID must be a non-negative integer");
      since = *v;
    }
    // A client that saw ids from another server run (higher than ours) starts over.
    if (since > map.seq()) since = 0;
    Reply r;
    r.stream = true;
    r.stream_since = since;
    return r;
  }

  void accept();
  void stop_all();
};

// One connection. Owns itself through the shared_ptrs its pending handlers hold.
struct HttpServer::Impl::Session : std::enable_shared_from_this<HttpServer::Impl::Session> {
  Impl* server;  // outlives every session (its io_context owns their handlers)
  tcp::socket socket;
  net::steady_timer deadline;  // request or write deadline; closes the socket when it passes
  net::steady_timer poll;      // SSE: next look at the event log
  beast::flat_buffer buffer;
  std::optional<CountingRequestParser> parser;
  std::size_t served = 0;
  bool closed = false;
  bool closing = false;  // answered for the last time: a deadline now ends a linger, not a request
  // SSE state
  bool streaming = false;
  bool chunked = true;
  std::uint64_t cursor = 0;
  Clock::time_point last_write{};
  std::array<char, 512> discard{};

  Session(Impl* s, tcp::socket sock)
      : server(s),
        socket(std::move(sock)),
        deadline(socket.get_executor()),
        poll(socket.get_executor()),
        // Room for a full header plus what a pipelining client sent after it.
        buffer(server->params.max_header_bytes + 16384) {}

  ~Session() {
    {
      std::lock_guard lock(server->sessions_mutex);
      server->sessions.erase(this);
    }
    if (streaming) --server->open_streams;
    --server->open_connections;
  }

  void start() {
    {
      std::lock_guard lock(server->sessions_mutex);
      server->sessions.emplace(this, weak_from_this());
    }
    beast::error_code ec;
    socket.set_option(tcp::no_delay(true), ec);
    read_request();
  }

  // Arms the deadline: when it passes, the socket is closed, which fails every
  // pending operation. A handler of an older wait that was already queued sees
  // a later expiry and does nothing.
  void arm(double seconds) {
    deadline.expires_after(std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(seconds)));
    deadline.async_wait([self = shared_from_this()](beast::error_code ec) {
      if (ec || self->closed || self->deadline.expiry() > Clock::now()) return;
      if (!self->closing) ++self->server->timed_out;
      self->close();
    });
  }

  void close() {
    if (closed) return;
    closed = true;
    beast::error_code ec;
    socket.shutdown(tcp::socket::shutdown_both, ec);
    socket.close(ec);
    deadline.cancel();
    poll.cancel();
  }

  void read_request() {
    if (closed || server->stopping) return close();
    parser.emplace(server->params.max_header_count);
    parser->header_limit(static_cast<std::uint32_t>(server->params.max_header_bytes));
    arm(server->params.request_timeout_s);
    http::async_read(socket, buffer, *parser,
                     [self = shared_from_this()](beast::error_code ec, std::size_t) { self->on_read(ec); });
  }

  void on_read(beast::error_code ec) {
    if (closed) return;
    if (ec == http::error::header_limit && parser->too_many_fields()) {
      ++server->header_too_large;
      return reply_and_close(http::status::request_header_fields_too_large,
                             fmt::format("more than {} header fields", server->params.max_header_count));
    }
    if (ec == http::error::header_limit || ec == http::error::buffer_overflow) {
      ++server->header_too_large;
      // A request line that alone fills the limit is a long URI (RFC 9110 15.5.15).
      const auto data = buffer.cdata();
      const std::string_view seen(static_cast<const char*>(data.data()), data.size());
      const bool uri = seen.find("\r\n") == std::string_view::npos;
      return reply_and_close(uri ? http::status::uri_too_long : http::status::request_header_fields_too_large,
                             uri ? "request line too long" : "request headers too large");
    }
    if (ec == http::error::unexpected_body)
      return reply_and_close(http::status::payload_too_large, "request bodies are not accepted");
    if (ec == http::error::end_of_stream || ec == net::error::eof || ec == net::error::operation_aborted ||
        ec == net::error::connection_reset || ec == net::error::bad_descriptor)
      return close();
    if (ec) return reply_and_close(http::status::bad_request, "bad request");
    const auto& req = parser->get();
    Reply r;
    try {
      r = server->handle(req.base());
    } catch (const std::exception& e) {
      r = error_reply(http::status::internal_server_error, e.what());
    }
    ++served;
    if (r.stream) return start_stream(r.stream_since, req.version());
    const bool keep = req.keep_alive() && served < server->params.max_requests_per_connection &&
                      !server->stopping;
    write_reply(std::move(r), req.method() == http::verb::head, req.version(), keep);
  }

  // unread: the request was not read to its end (a head over the limits, a body,
  // malformed): after the answer the connection is held unread, not drained (hold_close).
  void write_reply(Reply r, bool head, unsigned version, bool keep, bool unread = false) {
    auto res = std::make_shared<http::response<http::string_body>>(r.status, version);
    res->set(http::field::server, "rescuemap");
    res->set(http::field::content_type, r.content_type);
    for (const auto& [k, v] : r.headers) res->set(k, v);
    res->keep_alive(keep);
    res->body() = std::move(r.body);
    res->prepare_payload();
    if (head) res->body().clear();  // Content-Length stays that of the GET answer
    ++server->requests;
    arm(server->params.write_timeout_s);
    http::async_write(socket, *res, [self = shared_from_this(), res, keep, unread](beast::error_code ec, std::size_t) {
      if (ec || self->closed) return self->close();
      if (keep)
        self->read_request();
      else if (unread)
        self->hold_close();
      else
        self->linger_close();
    });
  }

  // Answers a request that cannot be read on (its head is too large or
  // malformed), then closes; the rest of its bytes are not parsed.
  void reply_and_close(http::status status, std::string_view message) {
    write_reply(error_reply(status, message), false, 11, false, true);
  }

  // After refusing a request that is still streaming in (a header bomb sends 15 MB),
  // half-close and read nothing more until the linger time is up, then close. The
  // client's sends block on the full receive window (receive_buffer_size in start())
  // instead of finding the connection closed at once and starting the next bomb: a
  // client that loops as fast as it can is held to one request per linger time per
  // connection, and the CPU it and the kernel spent pushing megabytes per bomb (the
  // mapper's lost pace, docs/server.md "Where the server spends CPU during an attack")
  // is not spent. The answer has reached the client long before the close (the RST it
  // may cause cannot lose it, RFC 9112 9.6). A held connection costs a socket and its
  // timer, and counts against max_connections like any other.
  void hold_close() {
    closing = true;
    beast::error_code ec;
    socket.shutdown(tcp::socket::shutdown_send, ec);
    arm(std::min(1.0, server->params.write_timeout_s));
  }

  // Half-closes and reads what the client still sends for a short while before
  // closing: closing with unread data makes the kernel send RST, which can make
  // the client lose the answer it has not read yet (RFC 9112 9.6).
  void linger_close() {
    closing = true;
    beast::error_code ec;
    socket.shutdown(tcp::socket::shutdown_send, ec);
    arm(std::min(1.0, server->params.write_timeout_s));
    drain(0);
  }

  // Reads into the request buffer's own storage (up to max_header_bytes + 16 KiB, already
  // there after a header bomb), not the 512-byte discard array, and at most 64 KiB: the
  // answer has long reached a client by then, and a header bomb that keeps streaming its
  // 15 MB head cost the HTTP threads ~2,000 reads for a 1 MiB linger (docs/server.md,
  // "Where the server spends CPU during an attack").
  void drain(std::size_t total) {
    if (closed) return;
    constexpr std::size_t kMaxDrain = 64 << 10;
    if (total > kMaxDrain) return close();
    buffer.clear();
    const auto room = buffer.prepare(std::max(buffer.capacity(), discard.size()));
    socket.async_read_some(room, [self = shared_from_this(), total](beast::error_code ec, std::size_t n) {
      if (ec || self->closed) return self->close();
      self->drain(total + n);
    });
  }

  // --- Server-Sent Events -------------------------------------------------------
  void start_stream(std::uint64_t since, unsigned version) {
    streaming = true;
    ++server->open_streams;
    ++server->requests;
    cursor = since;
    chunked = version >= 11;
    // The response is the rest of the connection: pipelined requests after it are not answered.
    std::string head = fmt::format(
        "HTTP/1.{} 200 OK\r\nServer: rescuemap\r\nContent-Type: text/event-stream\r\nCache-Control: no-cache\r\n"
        "X-Accel-Buffering: no\r\nConnection: close\r\n{}\r\n",
        version >= 11 ? 1 : 0, chunked ? "Transfer-Encoding: chunked\r\n" : "");
    // Reconnect delay for EventSource, and an early first byte so proxies and
    // the browser see the stream open.
    head += frame("retry: 2000\n\n");
    watch_peer();
    write_stream(std::move(head));
  }

  std::string frame(const std::string& payload) const { return chunked ? chunk(payload) : payload; }

  // A pending read on the stream's socket: it completes when the client closes
  // (or resets), and the stream is freed at once instead of at the next write.
  void watch_peer() {
    socket.async_read_some(net::buffer(discard), [self = shared_from_this()](beast::error_code ec, std::size_t) {
      if (ec || self->closed) return self->close();
      self->watch_peer();  // bytes after the request are ignored
    });
  }

  void write_stream(std::string bytes) {
    if (closed) return;
    auto out = std::make_shared<std::string>(std::move(bytes));
    arm(server->params.write_timeout_s);
    net::async_write(socket, net::buffer(*out), [self = shared_from_this(), out](beast::error_code ec, std::size_t) {
      if (ec || self->closed) return self->close();
      self->deadline.cancel();
      self->last_write = Clock::now();
      self->next_batch();
    });
  }

  void next_batch() {
    if (closed) return;
    const EventBatch batch = server->map.events_after(cursor, server->params.sse_batch, std::chrono::milliseconds(0));
    if (batch.closed || server->stopping) {
      // Server shutdown: end the stream cleanly (the browser reconnects to the next run).
      auto out = std::make_shared<std::string>(chunked ? "0\r\n\r\n" : "");
      arm(std::min(1.0, server->params.write_timeout_s));
      net::async_write(socket, net::buffer(*out),
                       [self = shared_from_this(), out](beast::error_code, std::size_t) { self->close(); });
      return;
    }
    if (!batch.events.empty()) {
      std::string payload;
      for (const MapEvent& e : batch.events) payload += sse_frame(e);
      cursor = batch.events.back().seq;
      return write_stream(frame(payload));
    }
    // Superseded events between cursor and last_seq need not be sent.
    cursor = std::max(cursor, batch.last_seq);
    if (Clock::now() - last_write >= std::chrono::duration<double>(server->params.heartbeat_s))
      return write_stream(frame(": ping\n\n"));
    poll.expires_after(std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(server->params.sse_poll_s)));
    poll.async_wait([self = shared_from_this()](beast::error_code ec) {
      if (ec || self->closed) return;
      self->next_batch();
    });
  }
};

void HttpServer::Impl::accept() {
  acceptor.async_accept(net::make_strand(ioc), [self = this](beast::error_code ec, tcp::socket sock) {
    if (self->stopping || !self->acceptor.is_open()) return;
    if (ec) {
      // Out of file descriptors (EMFILE) or similar: try again shortly instead of spinning.
      self->accept_retry.expires_after(std::chrono::milliseconds(50));
      self->accept_retry.async_wait([self](beast::error_code e) {
        if (!e) self->accept();
      });
      return;
    }
    ++self->accepted;
    if (self->open_connections.load() >= static_cast<std::size_t>(self->params.max_connections)) {
      ++self->refused;
      // Best effort, without blocking the acceptor: a short 503, then close.
      static constexpr char k503[] =
          "HTTP/1.1 503 Service Unavailable\r\nContent-Type: application/json\r\nContent-Length: 29\r\n"
          "Connection: close\r\nRetry-After: 1\r\n\r\n{\"error\":\"too many clients\"}\n";
      beast::error_code e;
      sock.non_blocking(true, e);
      sock.send(net::buffer(k503, sizeof k503 - 1), 0, e);
      sock.close(e);
    } else {
      ++self->open_connections;
      std::make_shared<Session>(self, std::move(sock))->start();
    }
    self->accept();
  });
}

void HttpServer::Impl::stop_all() {
  beast::error_code ec;
  acceptor.close(ec);
  accept_retry.cancel();
  std::vector<std::shared_ptr<Session>> open;
  {
    std::lock_guard lock(sessions_mutex);
    for (auto& [ptr, weak] : sessions)
      if (auto s = weak.lock()) open.push_back(std::move(s));  // null: being destroyed
  }
  // Each session is closed on its own strand.
  for (auto& s : open) net::post(s->socket.get_executor(), [s] { s->close(); });
}

HttpServer::HttpServer(LiveMap& map, HttpServerParams params, LiveTerrain* terrain) {
  params.validate();
  impl_ = std::make_unique<Impl>(map, std::move(params), terrain);
}

HttpServer::~HttpServer() { stop(); }

int HttpServer::start() {
  if (impl_->running) return impl_->bound_port;
  const auto& p = impl_->params;
  std::string host = p.listen == "[::1]" ? "::1" : p.listen == "localhost" ? "127.0.0.1" : p.listen;
  beast::error_code ec;
  const auto address = net::ip::make_address(host, ec);
  if (ec) throw std::runtime_error(fmt::format("cannot bind {}: not an IP address", p.listen));
  const tcp::endpoint ep(address, static_cast<unsigned short>(p.port));
  auto& a = impl_->acceptor;
  a.open(ep.protocol(), ec);
  if (!ec) a.set_option(net::socket_base::reuse_address(true), ec);
  // A fixed receive buffer, inherited by every accepted socket: requests are a head
  // (bodies are refused), so twice the head limit is all a client ever needs in flight.
  // Left to autotuning (tcp_rmem's maximum, 32 MiB here), a header bomb pushes megabytes
  // into the kernel per request before the 431 and the close reach it, and that copying
  // is CPU the mapper loses (docs/server.md, "Where the server spends CPU during an
  // attack"). Set before listen() so the window scale of each connection matches it.
  if (!ec)
    a.set_option(net::socket_base::receive_buffer_size(static_cast<int>(
                     std::clamp<std::size_t>(2 * p.max_header_bytes, 16 << 10, 256 << 10))),
                 ec);
  if (!ec) a.bind(ep, ec);
  if (!ec) a.listen(net::socket_base::max_listen_connections, ec);
  if (ec) {
    beast::error_code ignored;
    a.close(ignored);
    // ec names the cause: "Address already in use", "Cannot assign requested address" (not ours), ...
    if (p.port == 0) throw std::runtime_error(fmt::format("cannot bind {} (any port): {}", p.listen, ec.message()));
    throw std::runtime_error(fmt::format("cannot bind {}:{}: {}", p.listen, p.port, ec.message()));
  }
  impl_->bound_port = a.local_endpoint().port();
  impl_->running = true;
  impl_->accept();
  for (int i = 0; i < p.io_threads; ++i)
    impl_->threads.emplace_back([impl = impl_.get(), nice = p.io_nice] {
      lower_this_thread_priority(nice);
      impl->ioc.run();
    });
  return impl_->bound_port;
}

void HttpServer::stop() {
  if (!impl_ || !impl_->running) return;
  impl_->stopping = true;
  net::post(impl_->ioc, [impl = impl_.get()] { impl->stop_all(); });
  // Closed sessions finish their handlers and the loop runs out of work; a
  // session stuck in a handler for longer than this is cut by ioc.stop().
  const auto until = Clock::now() + std::chrono::seconds(2);
  while (impl_->open_connections.load() > 0 && Clock::now() < until)
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  impl_->ioc.stop();
  for (auto& t : impl_->threads)
    if (t.joinable()) t.join();
  impl_->threads.clear();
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

HttpServerStats HttpServer::stats() const {
  HttpServerStats s;
  s.open_connections = impl_->open_connections.load();
  s.open_streams = impl_->open_streams.load();
  s.accepted = impl_->accepted.load();
  s.refused = impl_->refused.load();
  s.requests = impl_->requests.load();
  s.timed_out = impl_->timed_out.load();
  s.header_too_large = impl_->header_too_large.load();
  return s;
}

}  // namespace rescuemap::server
