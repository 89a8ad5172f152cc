// src/io/reader_process_child.cpp — internal: the helper process's side (reader_process_wire.hpp).
//
// A helper serves one file per request with the in-process reader the request names, streaming
// what it delivers and reports; between files it waits for the next request. It runs only code
// of this executable and the decoding library, and leaves with _exit() (no atexit handlers, no
// static destructors: those are the parent's).
#include <cerrno>
#include <cstdio>
#include <span>
#include <vector>

#include <unistd.h>

#include "reader_process_wire.hpp"
#include "readers.hpp"

namespace horizon::io::detail {
namespace {

char* g_step = nullptr;  // the shared page; set only in a helper process

void step(const char* what) noexcept { std::snprintf(g_step, wire::kStepBytes, "%s", what); }

/// What the reader reported since the last call (errors and warnings: only the new ones).
class Reporter {
 public:
  std::string operator()(const EventReader& r, bool first) {
    wire::Out o;
    const auto& i = r.info();
    o.pod(i.format);
    o.str(i.file);
    o.str(i.camera);
    o.str(i.serial);
    o.pod(i.geometry);
    o.pod(i.geometry_known);
    o.pod(i.calibration.has_value());
    if (i.calibration) o.pod(*i.calibration);
    o.map(i.attributes);
    o.pod<std::uint64_t>(r.errors().size() - errors_);
    for (; errors_ < r.errors().size(); ++errors_) {
      const auto& e = r.errors()[errors_];
      o.str(e.file);
      o.pod(e.offset);
      o.str(e.expected);
    }
    o.pod<std::uint64_t>(r.warnings().size() - warnings_);
    for (; warnings_ < r.warnings().size(); ++warnings_) o.str(r.warnings()[warnings_]);
    o.map(r.violations());
    o.map(r.skipped());
    o.pod(r.skipped_event_data());
    o.pod<std::uint64_t>(r.streams().size());
    for (const auto& s : r.streams()) {
      o.str(s.name);
      o.str(s.type);
      o.str(s.encoding);
      o.pod(s.messages);
      o.pod(s.items);
      o.pod(s.first_t_us);
      o.pod(s.last_t_us);
      o.pod(s.decoded);
    }
    const auto& gt = first ? r.ground_truth() : std::vector<PoseSample>{};
    o.pod<std::uint64_t>(gt.size());
    o.s.append(reinterpret_cast<const char*>(gt.data()), gt.size() * sizeof(PoseSample));
    return std::move(o.s);
  }

 private:
  std::size_t errors_ = 0, warnings_ = 0;
};

/// Serves one file: its path, or (no path) its bytes; false if the parent is gone.
bool serve(int fd, InProcessReaderFactory make, const std::string& name, const std::string& path,
           const std::vector<std::byte>& data, const ReaderOptions& o) {
  using wire::Msg;
  using wire::MsgHeader;
  auto send = [fd](const MsgHeader& h, const std::string& body) {
    return wire::write_all(fd, &h, sizeof h) && wire::write_all(fd, body.data(), body.size());
  };
  auto refuse = [&](ErrorKind kind, const std::string& m) {
    return send({Msg::kRefused, static_cast<std::uint32_t>(kind), 0, 0, 0, m.size()}, m);
  };
  std::unique_ptr<EventReader> r;
  try {
    std::unique_ptr<ByteSource> src;
    if (path.empty())
      src = std::make_unique<MemorySource>(std::span<const std::byte>(data), name);
    else
      src = open_file_source(path);
    r = make(std::move(src), o);
  } catch (const Error& e) {
    return refuse(e.kind(), e.what());
  } catch (const std::exception& e) {
    return refuse(ErrorKind::kRuntime, e.what());
  }
  Reporter report;
  const std::string opened = report(*r, true);
  if (!send({Msg::kOpened, 0, 0, 0, 0, opened.size()}, opened)) return false;
  Batch b;
  for (;;) {
    ReadStatus st = ReadStatus::kError;
    try {
      st = r->next(b);
    } catch (const std::exception& e) {  // readers report faults as data; this is out of memory or alike
      step(e.what());
      ::_exit(wire::kChildFailed);
    }
    const std::string rep = report(*r, false);
    const MsgHeader h{Msg::kBatch, static_cast<std::uint32_t>(st), b.events.size(), b.imu.size(), b.triggers.size(),
                      rep.size()};
    if (!wire::write_all(fd, &h, sizeof h) ||
        !wire::write_all(fd, b.events.data(), b.events.size() * sizeof(events::Event)) ||
        !wire::write_all(fd, b.imu.data(), b.imu.size() * sizeof(ImuSample)) ||
        !wire::write_all(fd, b.triggers.data(), b.triggers.size() * sizeof(TriggerEvent)) ||
        !wire::write_all(fd, rep.data(), rep.size()))
      return false;
    if (st != ReadStatus::kOk) return true;
  }
}

}  // namespace

namespace wire {

namespace {
/// Runs `op` (read or write) until all n bytes moved; EINTR retried; false on an end or an error.
template <class Byte, class Op>
bool move_all(int fd, Byte* b, std::size_t n, Op op) noexcept {
  while (n > 0) {
    const ssize_t k = op(fd, b, n);
    if (k < 0 && errno == EINTR) continue;
    if (k <= 0) return false;
    b += k;
    n -= static_cast<std::size_t>(k);
  }
  return true;
}
}  // namespace

bool write_all(int fd, const void* p, std::size_t n) noexcept {
  return move_all(fd, static_cast<const char*>(p), n,
                  [](int f, const char* b, std::size_t m) { return ::write(f, b, m); });
}

bool read_all(int fd, void* p, std::size_t n) noexcept {
  return move_all(fd, static_cast<char*>(p), n, [](int f, char* b, std::size_t m) { return ::read(f, b, m); });
}

void helper_main(int req_fd, int resp_fd, char* step_page) {
  g_step = step_page;
  for (;;) {
    step("waiting for a file");
    Request q;
    std::string name, path;
    std::vector<std::byte> data;
    if (!read_all(req_fd, &q, sizeof q) || q.magic != Request::kMagic) ::_exit(0);  // the parent closed it
    name.resize(q.name_bytes);
    path.resize(q.path_bytes);
    data.resize(q.data_bytes);
    if (!read_all(req_fd, name.data(), name.size()) || !read_all(req_fd, path.data(), path.size()) ||
        !read_all(req_fd, data.data(), data.size()))
      ::_exit(0);
    ReaderOptions o;
    o.keep_going = q.keep_going;
    if (q.has_format) o.format = q.format;
    o.batch_events = q.batch_events;
    step("opening the file");
    if (!serve(resp_fd, q.make, name, path, data, o)) ::_exit(0);
  }
}

}  // namespace wire

void helper_step(const char* what, const char* name) noexcept {
  if (g_step == nullptr) return;
  std::snprintf(g_step, wire::kStepBytes, "%s%s%s", what, *name ? " " : "", name);
}

}  // namespace horizon::io::detail
