// src/cli/view_flags.hpp — the --view flags of `horizon run` and `horizon replay` (docs/view.md).
#pragma once

#include <CLI/CLI.hpp>
#include <cmath>
#include <string>

#include "flag_values.hpp"
#include "horizon/error.hpp"
#include "horizon/view/server.hpp"

namespace horizon::cli {

/// Defaults of the view's settings (the flags override them).
struct ViewDefaults {
  double rate_hz = 30.0;           ///< snapshots (frames) per second, (0, 240]
  int clients = 4;                 ///< viewers at once, 1..64
  double events_window_ms = 10.0;  ///< the event image: events of the last … ms
  int max_events = 2048;           ///< … at most this many (the newest)
};

struct ViewFlags {
  std::string view;  ///< [ADDR:]PORT; empty: no view
  bool allow_remote = false;
  double rate_hz = -1.0;  ///< < 0: not given (ViewDefaults::rate_hz)
  int clients = -1;       ///< < 0: not given (ViewDefaults::clients)
  [[nodiscard]] bool enabled() const { return !view.empty(); }
};

inline void add_view_flags(CLI::App* c, ViewFlags& f) {
  c->add_option("--view", f.view,
                "Serve the live view at [ADDR:]PORT (default address 127.0.0.1; PORT 0: any free port; docs/view.md; "
                "default: no view)");
  c->add_flag("--view-allow-remote", f.allow_remote, "Allow --view on a non-loopback address");
  c->add_option("--view-rate-hz", f.rate_hz, "Live view: snapshots (frames) per second (default 30)")
      ->check(number({"Hz", 0.0, 240.0, true, "more frames than a screen shows cost the reactor for nothing"}));
  c->add_option("--view-clients", f.clients, "Live view: viewers at once (default 4)")
      ->check(integer("viewers", 1, 64, "each viewer costs a frame encode and a send queue"));
}

/// Checks the flags (before anything runs) and fills the server's and the channel's settings.
/// Throws UsageError naming the flag.
inline view::ServerConfig view_server_config(const ViewFlags& f, const ViewDefaults& defaults,
                                             view::Channel::Config& channel) {
  if (!f.enabled()) {
    if (f.allow_remote) throw UsageError("--view-allow-remote needs --view [ADDR:]PORT");
    if (f.rate_hz >= 0 || f.clients >= 0) throw UsageError("--view-rate-hz / --view-clients need --view [ADDR:]PORT");
  }
  view::ServerConfig s;
  s.listen = view::parse_view_address(f.view, "--view");
  view::check_view_address(s.listen, f.allow_remote, "--view");
  s.allow_remote = f.allow_remote;
  s.max_viewers = defaults.clients;
  if (f.clients >= 0) {
    if (f.clients < 1 || f.clients > 64)
      throw UsageError("--view-clients: expected 1 ≤ n ≤ 64, got " + std::to_string(f.clients));
    s.max_viewers = f.clients;
  }
  channel.rate_hz = defaults.rate_hz;
  if (f.rate_hz >= 0) {
    if (!(f.rate_hz > 0 && f.rate_hz <= 240))
      throw UsageError("--view-rate-hz: expected 0 < Hz ≤ 240, got " + std::to_string(f.rate_hz));
    channel.rate_hz = f.rate_hz;
  }
  channel.events_window_us = static_cast<std::int64_t>(std::llround(defaults.events_window_ms * 1e3));
  channel.max_events = static_cast<std::size_t>(defaults.max_events);
  return s;
}

}  // namespace horizon::cli
