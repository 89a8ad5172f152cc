// horizon/view/server.hpp — the live view's web server (Boost.Beast, HTTP + WebSocket, its own thread).
//
// Serves the page embedded in the executable (GET /, /view.js, /view.css; no
// file is read from disk, nothing is fetched from elsewhere), /status.json, and
// the WebSocket /ws that streams FrameBuilder frames at the channel's rate. It
// reads the Channel and never writes to the daemon or the replay: no endpoint
// changes any state. Safe by default (docs/view.md, "Security"): loopback only
// unless allow_remote, Host and Origin checked (same origin, loopback names when
// bound to loopback), a bounded number of viewers and connections, bounded
// request headers, timeouts, and per-viewer send queues of a couple of frames —
// a viewer that does not keep up loses frames (counted), one that stops
// answering is closed.
#pragma once

#include <chrono>
#include <cstdint>
#include <memory>
#include <string>
#include <string_view>

#include "horizon/view/channel.hpp"
#include "horizon/view/frame.hpp"

namespace horizon::view {

/// `--view [ADDR:]PORT`: ADDR an IPv4 address, `localhost` or `[IPv6]`; PORT 0..65535 (0: any free port).
struct ViewAddress {
  std::string address = "127.0.0.1";
  std::uint16_t port = 0;
  [[nodiscard]] bool loopback() const;
};
/// Parses the flag's value; throws UsageError naming `flag` on a malformed one.
[[nodiscard]] ViewAddress parse_view_address(std::string_view spec, std::string_view flag = "--view");
/// Throws UsageError unless the address is loopback or allow_remote is set.
void check_view_address(const ViewAddress& a, bool allow_remote, std::string_view flag = "--view");

struct ServerConfig {
  ViewAddress listen;
  bool allow_remote = false;
  int max_viewers = 4;                               ///< WebSocket viewers at once
  int max_connections = 32;                          ///< TCP connections at once (HTTP and WebSocket)
  std::chrono::milliseconds http_timeout{10000};     ///< a request must arrive within this
  std::chrono::milliseconds ws_idle_timeout{10000};  ///< a viewer silent this long (pings unanswered) is closed
  std::size_t queue_frames = 2;                      ///< frames waiting per viewer beyond the one being sent
  int latency_every = 6;                             ///< latency histograms in every n-th frame
  int reactor_cpu = -1;  ///< the server thread runs on every CPU but this one (the daemon's pinned reactor)
};

class ViewServer {
 public:
  /// Binds and listens (throws RuntimeFailure naming the address when it cannot,
  /// UsageError for a non-loopback address without allow_remote). Serves after start().
  ViewServer(Channel& channel, const ServerConfig& config);
  ~ViewServer();
  ViewServer(const ViewServer&) = delete;
  ViewServer& operator=(const ViewServer&) = delete;

  void start();
  /// Closes every connection and joins the thread (idempotent).
  void stop();
  [[nodiscard]] std::uint16_t port() const noexcept;
  /// http://ADDR:PORT/
  [[nodiscard]] std::string url() const;
  /// The server's counters (a consistent copy; taken on the server thread once per frame period).
  [[nodiscard]] ServerStats stats() const;
  /// Blocks until a WebSocket viewer is connected or `timeout` passed; true if one is.
  bool wait_for_viewer(std::chrono::milliseconds timeout) const;
  /// One line for the end of a run: snapshots, frames, bytes, drops, refusals.
  [[nodiscard]] std::string summary_line(double run_s) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace horizon::view
