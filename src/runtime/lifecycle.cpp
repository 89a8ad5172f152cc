// src/runtime/lifecycle.cpp — SCHED_FIFO, affinity, mlockall, sd_notify.
#include "horizon/runtime/lifecycle.hpp"

#include <fmt/format.h>
#include <pthread.h>
#include <sched.h>
#include <sys/mman.h>
#include <systemd/sd-daemon.h>
#include <unistd.h>

#include <cerrno>
#include <cstdlib>
#include <cstring>

namespace horizon::runtime {

RtReport setup_realtime(int priority, int cpu, bool lock) {
  RtReport r;
  sched_param sp{};
  sp.sched_priority = priority;
  if (const int e = pthread_setschedparam(pthread_self(), SCHED_FIFO, &sp); e == 0) {
    r.fifo = true;
  } else {
    r.warnings.push_back(
        fmt::format("SCHED_FIFO priority {} not permitted ({}); running SCHED_OTHER "
                    "(grant CAP_SYS_NICE or LimitRTPRIO, see tools/horizon.service)",
                    priority, std::strerror(e)));
  }
  if (cpu >= 0) {
    cpu_set_t set;
    CPU_ZERO(&set);
    CPU_SET(static_cast<std::size_t>(cpu), &set);
    if (const int e = pthread_setaffinity_np(pthread_self(), sizeof set, &set); e == 0) {
      r.affinity = true;
    } else {
      r.warnings.push_back(fmt::format("cannot pin the reactor to CPU {} ({})", cpu, std::strerror(e)));
    }
  }
  if (lock) {
    if (::mlockall(MCL_CURRENT | MCL_FUTURE) == 0) {
      r.locked = true;
    } else {
      r.warnings.push_back(
          fmt::format("mlockall failed ({}); page faults may add latency "
                      "(grant CAP_IPC_LOCK or LimitMEMLOCK=infinity)",
                      std::strerror(errno)));
    }
  }
  return r;
}

bool leave_realtime(int reactor_cpu) noexcept {
  sched_param sp{};
  sp.sched_priority = 0;
  bool ok = pthread_setschedparam(pthread_self(), SCHED_OTHER, &sp) == 0;
  if (reactor_cpu >= 0 && reactor_cpu < CPU_SETSIZE) {
    cpu_set_t set;
    CPU_ZERO(&set);
    const long n = ::sysconf(_SC_NPROCESSORS_CONF);
    for (long c = 0; c < n && c < CPU_SETSIZE; ++c)
      if (c != reactor_cpu) CPU_SET(static_cast<std::size_t>(c), &set);
    ok = CPU_COUNT(&set) > 0 && pthread_setaffinity_np(pthread_self(), sizeof set, &set) == 0 && ok;
  }
  return ok;
}

SystemdNotifier::SystemdNotifier() {
  active_ = std::getenv("NOTIFY_SOCKET") != nullptr;
  std::uint64_t usec = 0;
  if (sd_watchdog_enabled(0, &usec) > 0) watchdog_usec_ = usec;
}

void SystemdNotifier::ready(const std::string& status) {
  if (active_) sd_notifyf(0, "READY=1\nSTATUS=%s", status.c_str());
}
void SystemdNotifier::watchdog() {
  if (active_) sd_notify(0, "WATCHDOG=1");
}
void SystemdNotifier::status(const std::string& status) {
  if (active_) sd_notifyf(0, "STATUS=%s", status.c_str());
}
void SystemdNotifier::stopping() {
  if (active_) sd_notify(0, "STOPPING=1");
}

}  // namespace horizon::runtime
