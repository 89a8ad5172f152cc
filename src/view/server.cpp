// src/view/server.cpp — HTTP + WebSocket server of the live view (Boost.Beast, one thread of its own).
#include "horizon/view/server.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <boost/asio.hpp>
#include <boost/beast/core.hpp>
#include <boost/beast/http.hpp>
#include <boost/beast/websocket.hpp>
#include <charconv>
#include <condition_variable>
#include <deque>
#include <mutex>
#include <optional>
#include <set>
#include <thread>

#include "horizon/error.hpp"
#include "horizon/runtime/lifecycle.hpp"
#include "page_assets.hpp"

namespace horizon::view {

namespace net = boost::asio;
namespace beast = boost::beast;
namespace http = beast::http;
namespace websocket = beast::websocket;
using tcp = net::ip::tcp;

// ---------------------------------------------------------------- addresses

bool ViewAddress::loopback() const {
  boost::system::error_code ec;
  const auto a = net::ip::make_address(address, ec);
  return !ec && a.is_loopback();
}

ViewAddress parse_view_address(std::string_view spec, std::string_view flag) {
  const auto bad = [&](std::string_view why) {
    return UsageError(
        fmt::format("{} {}: {}; expected [ADDR:]PORT (PORT 0..65535, ADDR an IPv4 address, localhost "
                    "or [IPv6])",
                    flag, spec, why));
  };
  ViewAddress a;
  std::string_view port = spec;
  if (!spec.empty() && spec.front() == '[') {  // [IPv6]:PORT
    const auto close = spec.find(']');
    if (close == std::string_view::npos || close + 1 >= spec.size() || spec[close + 1] != ':')
      throw bad("an IPv6 address must be written [ADDR]:PORT");
    a.address = std::string(spec.substr(1, close - 1));
    port = spec.substr(close + 2);
  } else if (const auto colon = spec.rfind(':'); colon != std::string_view::npos) {
    a.address = std::string(spec.substr(0, colon));
    port = spec.substr(colon + 1);
    if (a.address.find(':') != std::string::npos) throw bad("an IPv6 address must be written [ADDR]:PORT");
  }
  if (a.address == "localhost") a.address = "127.0.0.1";
  unsigned value = 0;
  const auto [end, ec] = std::from_chars(port.data(), port.data() + port.size(), value);
  if (port.empty() || ec != std::errc() || end != port.data() + port.size() || value > 65535)
    throw bad("not a port number");
  a.port = static_cast<std::uint16_t>(value);
  boost::system::error_code aec;
  (void)net::ip::make_address(a.address, aec);
  if (aec) throw bad("'" + a.address + "' is not an IP address");
  return a;
}

void check_view_address(const ViewAddress& a, bool allow_remote, std::string_view flag) {
  if (a.loopback() || allow_remote) return;
  const bool v6 = a.address.find(':') != std::string::npos;
  throw UsageError(fmt::format(
      "{} {}{}{}:{}: not a loopback address — the view would be reachable from the network; add "
      "--view-allow-remote to allow that (the view is read-only, but anyone who can reach the port sees the data)",
      flag, v6 ? "[" : "", a.address, v6 ? "]" : "", a.port));
}

// ---------------------------------------------------------------- the server

namespace {

struct Frame {
  std::shared_ptr<const std::string> data;
  bool text = false;
};

}  // namespace

struct ViewServer::Impl {
  Channel& ch;
  ServerConfig cfg;
  net::io_context ioc{1};
  tcp::acceptor acceptor{ioc};
  net::steady_timer timer{ioc};
  FrameBuilder builder;
  ServerStats st;  // server thread
  std::thread thread;
  bool stopped = false;
  int connections = 0;
  std::uint16_t bound_port = 0;
  std::set<std::string> allowed_hosts;  // empty: any (remote allowed)
  // bytes/s over the last second
  std::deque<std::pair<double, std::uint64_t>> byte_marks;
  double bytes_per_s = 0.0;
  std::chrono::steady_clock::time_point t0 = std::chrono::steady_clock::now();
  // copies for other threads
  mutable std::mutex mu;
  mutable std::condition_variable cv;
  ServerStats shared_st;
  std::string status_cache;

  struct WsSession;
  struct HttpSession;
  std::set<std::shared_ptr<WsSession>> sessions;
  std::set<HttpSession*> http_sessions;  // open HTTP connections (closed at stop)

  Impl(Channel& c, const ServerConfig& conf) : ch(c), cfg(conf), builder(c, conf.latency_every) {}

  [[nodiscard]] double now_s() const {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  }

  // ---- HTTP
  struct HttpSession : std::enable_shared_from_this<HttpSession> {
    Impl& s;
    beast::tcp_stream stream;
    beast::flat_buffer buffer;
    std::optional<http::request_parser<http::empty_body>> parser;
    bool counted = true;

    HttpSession(Impl& server, tcp::socket sock) : s(server), stream(std::move(sock)) { s.http_sessions.insert(this); }
    ~HttpSession() {
      s.http_sessions.erase(this);
      if (counted) --s.connections;
    }

    void run() { read(); }

    void read() {
      parser.emplace();
      parser->header_limit(8 * 1024);
      parser->body_limit(0);
      stream.expires_after(s.cfg.http_timeout);
      http::async_read(stream, buffer, *parser,
                       [self = shared_from_this()](beast::error_code ec, std::size_t) { self->on_read(ec); });
    }

    void on_read(beast::error_code ec) {
      if (ec == http::error::end_of_stream || ec == net::error::eof || ec == net::error::connection_reset ||
          ec == net::error::operation_aborted || s.stopped) {
        close();
        return;
      }
      if (ec == beast::error::timeout) {
        ++s.st.http_errors;
        send_error(http::status::request_timeout, "request not received in time", false);
        return;
      }
      if (ec) {  // malformed request: 400 (431 / 413 for the limits), then close
        ++s.st.http_errors;
        http::status code = http::status::bad_request;
        if (ec == http::error::header_limit) code = http::status::request_header_fields_too_large;
        if (ec == http::error::body_limit) code = http::status::payload_too_large;
        send_error(code, "malformed request: " + ec.message(), false);
        return;
      }
      ++s.st.http_requests;
      const auto& req = parser->get();
      if (websocket::is_upgrade(req)) {
        upgrade();
        return;
      }
      serve();
    }

    /// Host must be one of this server's names (loopback binding); Origin, when checked, its origin.
    [[nodiscard]] std::string host_problem(const http::request<http::empty_body>& req) const {
      const auto host = req[http::field::host];
      if (host.empty()) return "no Host header";
      if (!s.allowed_hosts.empty() && s.allowed_hosts.count(std::string(host)) == 0)
        return fmt::format("Host '{}' is not this server (expected {}:{})", std::string(host), "127.0.0.1",
                           s.bound_port);
      return {};
    }

    void upgrade() {
      const auto& req = parser->get();
      if (req.target() != "/ws") {
        ++s.st.http_errors;
        send_error(http::status::not_found, "WebSocket endpoint is /ws", false);
        return;
      }
      if (auto p = host_problem(req); !p.empty()) {
        ++s.st.http_errors;
        ++s.st.clients_refused;
        send_error(http::status::forbidden, "WebSocket refused: " + p, false);
        return;
      }
      const auto origin = req[http::field::origin];
      const std::string expected = "http://" + std::string(req[http::field::host]);
      if (origin != expected) {
        ++s.st.http_errors;
        ++s.st.clients_refused;
        send_error(http::status::forbidden,
                   origin.empty() ? "WebSocket refused: no Origin header (expected '" + expected + "')"
                                  : "WebSocket refused: Origin '" + std::string(origin) +
                                        "' is not this page's origin '" + expected + "'",
                   false);
        return;
      }
      counted = false;  // the WebSocket session takes over the connection count
      auto ws = std::make_shared<WsSession>(s, stream.release_socket());
      ws->accept(parser->release());
    }

    void serve() {
      const auto& req = parser->get();
      if (req.method() != http::verb::get && req.method() != http::verb::head) {
        ++s.st.http_errors;
        send_error(http::status::method_not_allowed, "read-only: only GET and HEAD", req.keep_alive(), true);
        return;
      }
      if (auto p = host_problem(req); !p.empty()) {
        ++s.st.http_errors;
        send_error(http::status::forbidden, p, false);
        return;
      }
      std::string target(req.target());
      if (const auto q = target.find('?'); q != std::string::npos) target.resize(q);
      std::string body, type;
      if (target == "/status.json") {
        body = s.status_cache.empty() ? s.builder.status_json(s.st, s.bytes_per_s) : s.status_cache;
        type = "application/json";
      } else if (const PageAsset* a = find_page_asset(target == "/" ? "/index.html" : target)) {
        body.assign(a->data, a->size);
        type = a->content_type;
      } else {
        ++s.st.http_errors;
        send_error(http::status::not_found, "no such page: " + target, req.keep_alive());
        return;
      }
      auto res = std::make_shared<http::response<http::string_body>>(http::status::ok, req.version());
      decorate(*res);
      res->set(http::field::content_type, type);
      res->keep_alive(req.keep_alive());
      if (req.method() == http::verb::head) {
        res->content_length(body.size());
      } else {
        res->body() = std::move(body);
        res->prepare_payload();
      }
      write(res, req.keep_alive() && req.method() != http::verb::head);
    }

    static void decorate(http::response<http::string_body>& res) {
      res.set(http::field::server, "horizon-view");
      res.set(http::field::cache_control, "no-store");
      res.set("X-Content-Type-Options", "nosniff");
      res.set("X-Frame-Options", "DENY");
      res.set("Referrer-Policy", "no-referrer");
      res.set("Content-Security-Policy",
              "default-src 'none'; script-src 'self'; style-src 'self'; img-src 'self' data:; connect-src 'self'; "
              "base-uri 'none'; form-action 'none'; frame-ancestors 'none'");
    }

    void send_error(http::status code, const std::string& why, bool keep_alive, bool allow_header = false) {
      auto res = std::make_shared<http::response<http::string_body>>(code, 11);
      decorate(*res);
      res->set(http::field::content_type, "text/plain; charset=utf-8");
      if (allow_header) res->set(http::field::allow, "GET, HEAD");
      res->keep_alive(keep_alive);
      res->body() = "horizon view: " + why + "\n";
      res->prepare_payload();
      write(res, keep_alive);
    }

    void write(const std::shared_ptr<http::response<http::string_body>>& res, bool again) {
      stream.expires_after(s.cfg.http_timeout);
      http::async_write(stream, *res, [self = shared_from_this(), res, again](beast::error_code ec, std::size_t) {
        if (ec || !again || self->s.stopped) {
          self->close();
          return;
        }
        self->read();
      });
    }

    void close() {
      beast::error_code ec;
      stream.socket().shutdown(tcp::socket::shutdown_send, ec);
      stream.close();
    }
  };

  // ---- WebSocket viewer
  struct WsSession : std::enable_shared_from_this<WsSession> {
    Impl& s;
    websocket::stream<beast::tcp_stream> ws;
    beast::flat_buffer rbuf;
    std::deque<Frame> queue;  // front: being written
    bool writing = false;
    bool registered = false;
    bool closing = false;
    std::uint64_t dropped = 0;

    WsSession(Impl& server, tcp::socket sock) : s(server), ws(std::move(sock)) {}
    ~WsSession() { --s.connections; }

    void accept(http::request<http::empty_body> req) {
      beast::get_lowest_layer(ws).expires_never();
      websocket::stream_base::timeout t{};
      t.handshake_timeout = std::chrono::seconds(5);
      t.idle_timeout = s.cfg.ws_idle_timeout;
      t.keep_alive_pings = true;
      ws.set_option(t);
      ws.read_message_max(1024);
      ws.set_option(websocket::stream_base::decorator(
          [](websocket::response_type& res) { res.set(http::field::server, "horizon-view"); }));
      const bool full = static_cast<int>(s.sessions.size()) >= s.cfg.max_viewers;
      ws.async_accept(req, [self = shared_from_this(), full](beast::error_code ec) { self->on_accept(ec, full); });
    }

    void on_accept(beast::error_code ec, bool full) {
      if (ec || s.stopped) {
        if (ec) ++s.st.ws_errors;
        return;
      }
      if (full || static_cast<int>(s.sessions.size()) >= s.cfg.max_viewers) {
        ++s.st.clients_refused;
        const std::string why = fmt::format("too many viewers: {} connected, the limit is {} (--view-clients)",
                                            s.sessions.size(), s.cfg.max_viewers);
        ws.async_close(websocket::close_reason(websocket::close_code::try_again_later, why),
                       [self = shared_from_this()](beast::error_code) {});
        return;
      }
      ++s.st.clients_total;
      registered = true;
      s.sessions.insert(shared_from_this());
      s.ch.viewers.store(static_cast<int>(s.sessions.size()), std::memory_order_relaxed);
      s.cv.notify_all();
      send({std::make_shared<const std::string>(s.builder.hello_json()), true});
      read();
    }

    void read() {
      ws.async_read(rbuf, [self = shared_from_this()](beast::error_code ec, std::size_t) {
        if (ec) {
          if (ec != websocket::error::closed && ec != net::error::operation_aborted && ec != net::error::eof &&
              ec != beast::error::timeout && ec != net::error::connection_reset)
            ++self->s.st.ws_errors;
          if (ec == beast::error::timeout) ++self->s.st.clients_closed_stalled;
          self->finish();
          return;
        }
        self->rbuf.consume(self->rbuf.size());  // read-only: whatever a viewer sends is ignored
        self->read();
      });
    }

    /// Queues a frame; when the viewer is still busy, the oldest waiting frame is dropped.
    void send(Frame f) {
      if (closing) return;
      if (queue.size() >= 1 + s.cfg.queue_frames) {
        auto victim = std::find_if(queue.begin() + 1, queue.end(), [](const Frame& q) { return !q.text; });
        if (victim != queue.end()) {
          queue.erase(victim);
          ++dropped;
          ++s.st.frames_dropped;
        }
      }
      queue.push_back(std::move(f));
      if (!writing) write_next();
    }

    void write_next() {
      if (queue.empty() || closing) {
        writing = false;
        return;
      }
      writing = true;
      ws.text(queue.front().text);
      ws.async_write(net::buffer(*queue.front().data),
                     [self = shared_from_this()](beast::error_code ec, std::size_t n) {
                       if (ec) {
                         self->writing = false;
                         self->finish();
                         return;
                       }
                       ++self->s.st.frames_sent;
                       self->s.st.bytes_sent += n;
                       self->queue.pop_front();
                       self->write_next();
                     });
    }

    void finish() {
      if (!registered) return;
      registered = false;
      closing = true;
      queue.clear();
      s.sessions.erase(shared_from_this());
      s.ch.viewers.store(static_cast<int>(s.sessions.size()), std::memory_order_relaxed);
      beast::error_code ec;
      beast::get_lowest_layer(ws).socket().close(ec);
    }

    void shutdown() {
      closing = true;
      beast::error_code ec;
      beast::get_lowest_layer(ws).socket().close(ec);
    }
  };

  void do_accept() {
    acceptor.async_accept(net::make_strand(ioc), [this](beast::error_code ec, tcp::socket sock) {
      if (stopped) return;
      if (!ec) {
        ++connections;
        if (connections > cfg.max_connections) {
          // Over the limit: a short 503 and close (the session still counts until it is gone).
          auto h = std::make_shared<HttpSession>(*this, std::move(sock));
          ++st.clients_refused;
          ++st.http_errors;
          h->send_error(http::status::service_unavailable,
                        fmt::format("too many connections (limit {})", cfg.max_connections), false);
        } else {
          std::make_shared<HttpSession>(*this, std::move(sock))->run();
        }
      }
      do_accept();
    });
  }

  void arm_timer() {
    const auto period = std::chrono::duration<double>(0.5 / ch.config().rate_hz);
    timer.expires_after(std::chrono::duration_cast<std::chrono::steady_clock::duration>(period));
    timer.async_wait([this](beast::error_code ec) {
      if (ec || stopped) return;
      on_timer();
      arm_timer();
    });
  }

  void on_timer() {
    const double t = now_s();
    byte_marks.emplace_back(t, st.bytes_sent);
    while (byte_marks.size() > 2 && t - byte_marks[1].first >= 1.0) byte_marks.pop_front();
    if (byte_marks.size() >= 2 && t > byte_marks.front().first)
      bytes_per_s =
          static_cast<double>(byte_marks.back().second - byte_marks.front().second) / (t - byte_marks.front().first);
    std::string frame;
    if (builder.next(st, bytes_per_s, frame)) {
      ++st.frames_built;
      auto data = std::make_shared<const std::string>(std::move(frame));
      for (const auto& v : std::vector<std::shared_ptr<WsSession>>(sessions.begin(), sessions.end()))
        v->send({data, false});
      status_cache = builder.status_json(st, bytes_per_s);
    }
    std::lock_guard<std::mutex> lock(mu);
    shared_st = st;
  }
};

ViewServer::ViewServer(Channel& channel, const ServerConfig& config) : impl_(std::make_unique<Impl>(channel, config)) {
  check_view_address(config.listen, config.allow_remote);
  Impl& s = *impl_;
  boost::system::error_code ec;
  const tcp::endpoint ep(net::ip::make_address(config.listen.address), config.listen.port);
  const auto fail = [&](const char* what) {
    return RuntimeFailure(
        fmt::format("--view {}:{}: cannot {}: {}", config.listen.address, config.listen.port, what, ec.message()));
  };
  s.acceptor.open(ep.protocol(), ec);
  if (ec) throw fail("open a socket");
  s.acceptor.set_option(net::socket_base::reuse_address(true), ec);
  s.acceptor.bind(ep, ec);
  if (ec) throw fail("bind");
  s.acceptor.listen(net::socket_base::max_listen_connections, ec);
  if (ec) throw fail("listen");
  s.bound_port = s.acceptor.local_endpoint().port();
  if (!config.allow_remote || config.listen.loopback()) {
    for (const char* h : {"127.0.0.1", "localhost", "[::1]"})
      s.allowed_hosts.insert(fmt::format("{}:{}", h, s.bound_port));
  }
}

ViewServer::~ViewServer() { stop(); }

void ViewServer::start() {
  Impl& s = *impl_;
  s.do_accept();
  s.arm_timer();
  s.thread = std::thread([&s] {
    runtime::leave_realtime(s.cfg.reactor_cpu);  // never on the reactor's CPU, never at its priority
    s.ioc.run();
  });
}

void ViewServer::stop() {
  Impl& s = *impl_;
  if (!s.thread.joinable()) return;
  net::post(s.ioc, [&s] {
    s.stopped = true;
    boost::system::error_code ec;
    s.acceptor.close(ec);
    s.timer.cancel();
    for (const auto& v : std::vector<std::shared_ptr<Impl::WsSession>>(s.sessions.begin(), s.sessions.end()))
      v->shutdown();
    for (Impl::HttpSession* h : s.http_sessions) h->stream.socket().close(ec);
  });
  // Let the handlers drain (closed sockets complete at once), then stop whatever is left.
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(2);
  while (!s.ioc.stopped() && std::chrono::steady_clock::now() < deadline)
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  s.ioc.stop();
  s.thread.join();
  std::lock_guard<std::mutex> lock(s.mu);
  s.shared_st = s.st;
}

std::uint16_t ViewServer::port() const noexcept { return impl_->bound_port; }

std::string ViewServer::url() const {
  const std::string& a = impl_->cfg.listen.address;
  const bool v6 = a.find(':') != std::string::npos;
  return fmt::format("http://{}{}{}:{}/", v6 ? "[" : "", a, v6 ? "]" : "", impl_->bound_port);
}

ServerStats ViewServer::stats() const {
  std::lock_guard<std::mutex> lock(impl_->mu);
  return impl_->shared_st;
}

bool ViewServer::wait_for_viewer(std::chrono::milliseconds timeout) const {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  while (impl_->ch.viewers.load(std::memory_order_relaxed) == 0) {
    if (std::chrono::steady_clock::now() >= deadline) return false;
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  return true;
}

std::string ViewServer::summary_line(double run_s) const {
  const ServerStats st = stats();
  const Channel& ch = impl_->ch;
  const double per_s = run_s > 0 ? 1.0 / run_s : 0.0;
  return fmt::format(
      "view: {} snapshots published ({:.1f}/s, {} replaced unread), {} frames built, {} sent ({:.1f} kB, {:.1f} kB/s), "
      "{} dropped to slow viewers, {} viewers, {} refused, {} closed unresponsive, {} HTTP requests ({} errors), {} "
      "WebSocket errors",
      ch.snapshots.published(), static_cast<double>(ch.snapshots.published()) * per_s, ch.snapshots.replaced(),
      st.frames_built, st.frames_sent, static_cast<double>(st.bytes_sent) / 1e3,
      static_cast<double>(st.bytes_sent) / 1e3 * per_s, st.frames_dropped, st.clients_total, st.clients_refused,
      st.clients_closed_stalled, st.http_requests, st.http_errors, st.ws_errors);
}

}  // namespace horizon::view
