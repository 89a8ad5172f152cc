// src/io/reader_process.cpp — internal: readers decoded in a helper process (reader_process.hpp).
//
// The parent's side. Helpers are forked on demand and kept: a helper that answered a whole
// file — read it to the end, or refused it, or reported an error in it, all through the
// library's own error paths — goes back to a small pool and serves the next file, so a process
// reading many files forks rarely, and the copy-on-write faults of a fresh fork are paid once
// (on this machine they made a freshly forked helper decode ten times slower than the parent,
// and a fork per file held fuzz_hdf5 to 58 inputs/s). A helper that crashed, stalled, sent a
// malformed message or was left in the middle of a file is stopped, never reused; so is one
// that served kMaxFiles files, which bounds what a library leaking on damaged files (libhdf5
// 1.10 does, docs/fuzzing-readers.md) can accumulate. The child runs ahead of the parent by what its
// pipe holds (1 MiB), so decoding and the caller's work overlap.
#include "reader_process.hpp"

#include <algorithm>
#include <cerrno>
#include <csignal>
#include <cstdio>
#include <cstring>
#include <mutex>
#include <string>
#include <vector>

#include <fcntl.h>
#include <poll.h>
#include <sys/mman.h>
#include <sys/prctl.h>
#include <sys/wait.h>
#include <unistd.h>

#include "reader_process_wire.hpp"
#include "readers.hpp"

namespace horizon::io::detail {
namespace {

using wire::Msg;
using wire::MsgHeader;

// Sanity bounds on what a child announces (a child whose memory a crashing library damaged
// could announce anything): far above what a reader delivers per batch.
constexpr std::uint64_t kMaxItems = 1ULL << 28;
constexpr std::uint64_t kMaxReport = 1ULL << 30;
constexpr std::size_t kMaxIdle = 4;
constexpr unsigned kMaxFiles = 256;

struct Helper {
  pid_t pid = -1;
  int req = -1, resp = -1;  // our ends: requests to it, its answers
  char* step = nullptr;     // shared page: what it is doing
  unsigned files = 0;       // files it was handed
  explicit operator bool() const { return pid > 0; }
};

void close_fd(int& fd) noexcept {
  if (fd >= 0) ::close(fd);
  fd = -1;
}

/// Waits for a stopped helper; its wait status, or -1.
int reap(pid_t pid) noexcept {
  int status = 0;
  pid_t r;
  do r = ::waitpid(pid, &status, 0);
  while (r < 0 && errno == EINTR);
  return r > 0 ? status : -1;
}

class Pool {
 public:
  ~Pool() { stop_idle(); }

  Helper take(void (*prepare)()) {
    std::lock_guard lock(m_);
    adopt();
    while (!idle_.empty()) {
      Helper h = idle_.back();
      idle_.pop_back();
      if (::waitpid(h.pid, nullptr, WNOHANG) == 0) return h;  // still there
      h.pid = -1;                                             // it ended while idle (reaped just now)
      retire(h);
    }
    return spawn(prepare);
  }

  void give_back(Helper& h) {
    std::lock_guard lock(m_);
    adopt();
    if (idle_.size() < kMaxIdle && h.files < kMaxFiles)
      idle_.push_back(h);
    else
      retire(h);
    h = Helper{};
  }

  /// Stops a helper and frees what it held; its wait status (-1 if it was reaped already).
  static int retire(Helper& h) noexcept {
    close_fd(h.req);
    close_fd(h.resp);
    int status = -1;
    if (h.pid > 0) {
      ::kill(h.pid, SIGKILL);  // a child that closed its pipe has ended and its status is set already
      status = reap(h.pid);
    }
    if (h.step != nullptr) ::munmap(h.step, wire::kStepBytes);
    h = Helper{};
    return status;
  }

  void stop_idle() {
    std::lock_guard lock(m_);
    adopt();
    for (auto& h : idle_) retire(h);
    idle_.clear();
  }

 private:
  // After a fork of this whole process (not by the pool), the helpers are the original's.
  void adopt() {
    if (owner_ == ::getpid()) return;
    for (auto& h : idle_) {
      close_fd(h.req);
      close_fd(h.resp);
    }
    idle_.clear();
    owner_ = ::getpid();
  }

  Helper spawn(void (*prepare)()) {
    Helper h;
    h.step = static_cast<char*>(
        ::mmap(nullptr, wire::kStepBytes, PROT_READ | PROT_WRITE, MAP_SHARED | MAP_ANONYMOUS, -1, 0));
    if (h.step == MAP_FAILED) {
      h.step = nullptr;
      throw RuntimeFailure(std::string("cannot map memory for a helper process: ") + std::strerror(errno));
    }
    std::snprintf(h.step, wire::kStepBytes, "starting");
    int to_child[2] = {-1, -1}, from_child[2] = {-1, -1};
    if (::pipe2(to_child, O_CLOEXEC) != 0 || ::pipe2(from_child, O_CLOEXEC) != 0) {
      const int e = errno;
      for (int fd : {to_child[0], to_child[1], from_child[0], from_child[1]})
        if (fd >= 0) ::close(fd);
      retire(h);
      throw RuntimeFailure(std::string("cannot make a pipe to a helper process: ") + std::strerror(e));
    }
    ::fcntl(from_child[1], F_SETPIPE_SZ, 1 << 20);  // best effort: the child runs ahead by up to 1 MiB
    if (prepare) prepare();
    const pid_t parent = ::getpid();
    h.pid = ::fork();
    if (h.pid == 0) {
      // It keeps standard input, output and error and its two pipe ends; every other descriptor
      // (the other helpers' pipes, the caller's files, sockets and devices) is the parent's.
      const auto [lo, hi] = std::minmax(to_child[0], from_child[1]);
      if (lo > 3) ::close_range(3, static_cast<unsigned>(lo - 1), 0);
      if (hi > lo + 1) ::close_range(static_cast<unsigned>(lo + 1), static_cast<unsigned>(hi - 1), 0);
      ::close_range(static_cast<unsigned>(hi + 1), ~0U, 0);
      // A crash is the default action of its signal, seen by the parent (not a sanitizer's or
      // fuzzer's report); the terminal's Ctrl-C is the parent's to handle; a gone parent is an
      // error on write or the end of the requests, and a killed parent kills the child.
      for (int s : {SIGSEGV, SIGFPE, SIGBUS, SIGILL, SIGABRT, SIGTRAP, SIGSYS}) std::signal(s, SIG_DFL);
      for (int s : {SIGPIPE, SIGINT, SIGQUIT, SIGHUP}) std::signal(s, SIG_IGN);
      ::prctl(PR_SET_PDEATHSIG, SIGKILL);
      if (::getppid() != parent) ::_exit(0);
      wire::helper_main(to_child[0], from_child[1], h.step);
    }
    const int fork_errno = errno;
    ::close(to_child[0]);
    ::close(from_child[1]);
    h.req = to_child[1];
    h.resp = from_child[0];
    if (h.pid < 0) {
      h.pid = -1;
      retire(h);
      throw RuntimeFailure(std::string("cannot start a helper process: ") + std::strerror(fork_errno));
    }
    return h;
  }

  std::mutex m_;
  pid_t owner_ = ::getpid();
  std::vector<Helper> idle_;
};

Pool& pool() {
  static Pool p;
  return p;
}

class HelperReader final : public EventReader {
 public:
  HelperReader(InProcessReaderFactory make, std::unique_ptr<ByteSource> src, const ReaderOptions& o, Format f,
               const HelperProcessOptions& h)
      : h_(h) {
    options_ = o;
    info_.format = f;
    info_.file = src->name();
    wire::Request q;
    q.make = make;
    q.keep_going = o.keep_going;
    q.has_format = o.format.has_value();
    q.format = o.format.value_or(Format::kUnknown);
    q.batch_events = o.batch_events;
    const std::string path = src->path().string();
    std::vector<std::byte> data;
    if (path.empty()) {  // not a file: the child gets the bytes
      data.resize(src->size());
      data.resize(src->read_at(0, data));
    }
    q.name_bytes = info_.file.size();
    q.path_bytes = path.size();
    q.data_bytes = data.size();
    // A pooled helper may have gone since (killed from outside): then one fresh helper is tried.
    for (int attempt = 0;; ++attempt) {
      helper_ = pool().take(h_.prepare);
      if (wire::write_all(helper_.req, &q, sizeof q) && wire::write_all(helper_.req, info_.file.data(), q.name_bytes) &&
          wire::write_all(helper_.req, path.data(), q.path_bytes) &&
          wire::write_all(helper_.req, data.data(), q.data_bytes)) {
        ++helper_.files;
        break;
      }
      const int e = errno;
      Pool::retire(helper_);
      if (attempt > 0)
        throw RuntimeFailure(info_.file + ": cannot hand the file to a helper process: " + std::strerror(e));
    }
    MsgHeader m;
    std::string body;
    if (!receive(m) || !well_formed(m.kind == Msg::kOpened || m.kind == Msg::kRefused) || !body_of(m, body))
      throw InputError(ReadError{info_.file, 0, ended()}.message());
    if (m.kind == Msg::kRefused) {
      pool().give_back(helper_);
      switch (static_cast<ErrorKind>(m.value)) {
        case ErrorKind::kUsage: throw UsageError(body);
        case ErrorKind::kInput: throw InputError(body);
        default: throw RuntimeFailure(body);
      }
    }
    if (!well_formed(apply(body, true))) throw InputError(ReadError{info_.file, 0, ended()}.message());
  }

  ~HelperReader() override { Pool::retire(helper_); }

  ReadStatus next(Batch& out) override {
    out.clear();
    if (done_) return final_;
    MsgHeader m;
    std::string body;
    if (!receive(m) ||
        !well_formed(m.kind == Msg::kBatch && m.events <= kMaxItems && m.imu <= kMaxItems && m.triggers <= kMaxItems) ||
        !read_items(out.events, m.events) || !read_items(out.imu, m.imu) || !read_items(out.triggers, m.triggers) ||
        !body_of(m, body) || !well_formed(apply(body, false))) {
      out.clear();
      errors_.push_back(ReadError{info_.file, 0, ended()});
      done_ = true;
      return final_ = ReadStatus::kError;
    }
    const auto st = static_cast<ReadStatus>(m.value);
    if (st != ReadStatus::kOk) {
      done_ = true;
      final_ = st;
      pool().give_back(helper_);  // it answered the whole file: fit for the next one
    }
    return st;
  }

 private:
  /// Reads exactly n bytes; false at the end of the pipe, on an error, or after the stall timeout.
  bool read_exact(void* p, std::size_t n) {
    auto* b = static_cast<char*>(p);
    while (n > 0) {
      pollfd pf{helper_.resp, POLLIN, 0};
      const int pr = ::poll(&pf, 1, h_.stall_timeout_ms);
      if (pr < 0 && errno == EINTR) continue;
      if (pr == 0) {
        stalled_ = true;
        return false;
      }
      const ssize_t r = ::read(helper_.resp, b, n);
      if (r < 0 && errno == EINTR) continue;
      if (r <= 0) return false;
      b += r;
      n -= static_cast<std::size_t>(r);
    }
    return true;
  }
  bool receive(MsgHeader& m) { return helper_ && read_exact(&m, sizeof m); }
  bool well_formed(bool ok) {
    malformed_ = malformed_ || !ok;
    return ok;
  }
  bool body_of(const MsgHeader& m, std::string& body) {
    if (!well_formed(m.report <= kMaxReport)) return false;
    body.resize(m.report);
    return read_exact(body.data(), body.size());
  }
  template <class T>
  bool read_items(std::vector<T>& v, std::uint64_t n) {
    v.resize(n);
    return read_exact(v.data(), n * sizeof(T));
  }

  bool apply(const std::string& body, bool first) try {
    wire::In in(body);
    info_.format = in.pod<Format>();
    info_.file = in.str();
    info_.camera = in.str();
    info_.serial = in.str();
    info_.geometry = in.pod<events::SensorGeometry>();
    info_.geometry_known = in.pod<bool>();
    if (in.pod<bool>())
      info_.calibration = in.pod<std::array<double, 9>>();
    else
      info_.calibration.reset();
    in.map(info_.attributes);
    for (auto n = in.pod<std::uint64_t>(); n > 0; --n) {
      ReadError e;
      e.file = in.str();
      e.offset = in.pod<std::uint64_t>();
      e.expected = in.str();
      errors_.push_back(std::move(e));
    }
    for (auto n = in.pod<std::uint64_t>(); n > 0; --n) warnings_.push_back(in.str());
    in.map(violations_);
    in.map(skipped_);
    skipped_event_data_ = in.pod<bool>();
    streams_.clear();
    for (auto n = in.pod<std::uint64_t>(); n > 0; --n) {
      StreamInfo s;
      s.name = in.str();
      s.type = in.str();
      s.encoding = in.str();
      s.messages = in.pod<std::uint64_t>();
      s.items = in.pod<std::uint64_t>();
      s.first_t_us = in.pod<std::int64_t>();
      s.last_t_us = in.pod<std::int64_t>();
      s.decoded = in.pod<bool>();
      streams_.push_back(std::move(s));
    }
    const auto poses = in.pod<std::uint64_t>();
    if (first) ground_truth_.clear();
    for (auto n = poses; n > 0; --n) ground_truth_.push_back(in.pod<PoseSample>());
    return true;
  } catch (const std::exception&) {
    return false;
  }

  /// Why the helper stopped answering: stops it and names the cause.
  std::string ended() {
    const std::string step = helper_.step ? std::string(helper_.step, ::strnlen(helper_.step, wire::kStepBytes - 1))
                                          : std::string("starting");
    const int status = Pool::retire(helper_);
    const std::string lib = h_.library;
    const std::string head = "a file " + lib + " can decode: ";
    if (malformed_)
      return head + "horizon's helper process sent a malformed report while " + step + " (it was stopped)";
    if (stalled_) {
      char secs[32];
      std::snprintf(secs, sizeof secs, "%g s", h_.stall_timeout_ms / 1000.0);
      return head + lib + " made no progress for " + secs + " while " + step +
             " (it ran in horizon's helper process, which was stopped)";
    }
    if (status >= 0 && WIFSIGNALED(status)) {
      const int sig = WTERMSIG(status);
      const char* abbrev = ::sigabbrev_np(sig);
      return head + lib + " crashed on it (SIG" + (abbrev ? abbrev : "?") + ", signal " + std::to_string(sig) +
             ") while " + step + "; the file is damaged (the crash was confined to horizon's helper process)";
    }
    if (status >= 0 && WIFEXITED(status) && WEXITSTATUS(status) == wire::kChildFailed)
      return head + "decoding it failed: " + step;
    if (status >= 0 && WIFEXITED(status))
      return head + "horizon's helper process for it ended (exit " + std::to_string(WEXITSTATUS(status)) + ") while " +
             step;
    return head + "horizon's helper process for it stopped answering while " + step;
  }

  HelperProcessOptions h_;
  Helper helper_;
  bool done_ = false, stalled_ = false, malformed_ = false;
  ReadStatus final_ = ReadStatus::kEnd;
};

}  // namespace

std::unique_ptr<EventReader> make_reader_in_helper(InProcessReaderFactory make, std::unique_ptr<ByteSource> src,
                                                   const ReaderOptions& o, Format f, const HelperProcessOptions& h) {
  return std::make_unique<HelperReader>(make, std::move(src), o, f, h);
}

void stop_idle_helpers() { pool().stop_idle(); }

}  // namespace horizon::io::detail
