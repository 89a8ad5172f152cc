// horizon/runtime/lifecycle.hpp — real-time set-up and systemd notification.
//
// setup_realtime() tries SCHED_FIFO at the given priority, pins the calling
// thread to a CPU and mlockall()s; each step that is not permitted is reported
// in RtReport (the daemon logs a warning and runs anyway). SystemdNotifier
// wraps sd_notify: READY=1 once the loop runs, WATCHDOG=1 at half the
// WatchdogSec interval systemd asks for, STOPPING=1 at shutdown; all no-ops
// when not started by systemd. Start-up / shutdown only.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

namespace horizon::runtime {

struct RtReport {
  bool fifo = false;
  bool affinity = false;
  bool locked = false;
  std::vector<std::string> warnings;  ///< one line per step that failed, with errno text
};

/// priority 1..99; cpu < 0 skips pinning; lock = mlockall(MCL_CURRENT|MCL_FUTURE).
RtReport setup_realtime(int priority, int cpu, bool lock);

/// For a helper thread of a real-time daemon (the view's server, the trace writer): the calling
/// thread takes SCHED_OTHER (a thread inherits its creator's SCHED_FIFO priority, and a FIFO
/// helper at the reactor's priority would hold the reactor off its CPU until it blocks) and
/// every CPU but `reactor_cpu` (a thread inherits its creator's affinity too; this kernel does not
/// preempt system calls, so a helper's long write on the reactor's CPU delays the reactor even at
/// a lower priority). reactor_cpu < 0: only the policy. False if a step was refused (the thread
/// then runs as it was; a single-CPU machine keeps its one CPU).
bool leave_realtime(int reactor_cpu) noexcept;

class SystemdNotifier {
 public:
  SystemdNotifier();
  /// True when NOTIFY_SOCKET is set (started by systemd with Type=notify).
  [[nodiscard]] bool active() const noexcept { return active_; }
  /// Watchdog period systemd wants pings at [µs] (0 = no watchdog).
  [[nodiscard]] std::uint64_t watchdog_usec() const noexcept { return watchdog_usec_; }
  void ready(const std::string& status);
  void watchdog();
  void status(const std::string& status);
  void stopping();

 private:
  bool active_ = false;
  std::uint64_t watchdog_usec_ = 0;
};

}  // namespace horizon::runtime
