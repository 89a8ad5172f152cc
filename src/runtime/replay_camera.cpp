// src/runtime/replay_camera.cpp — read-ahead ring, absolute one-shot timerfd, decode on delivery.
#include "horizon/runtime/replay_camera.hpp"

#include <sys/timerfd.h>
#include <unistd.h>

#include <fmt/format.h>
#include <spdlog/sinks/stdout_color_sinks.h>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <boost/asio/posix/stream_descriptor.hpp>
#include <boost/asio/post.hpp>
#include <cerrno>
#include <cmath>
#include <functional>
#include <limits>
#include <system_error>
#include <vector>

#include "horizon/io/capture.hpp"
#include "horizon/io/event_reader.hpp"
#include "horizon/protocol/davis_wire.hpp"
#include "horizon/runtime/clock.hpp"
#include "horizon/runtime/davis_stream.hpp"

namespace horizon::runtime {
namespace {

constexpr const char* kKey = "camera.replay.file";
constexpr std::size_t kRingSlots = 64;                             // read-ahead transfers
constexpr std::size_t kRingBytes = std::size_t{4} << 20;           // read-ahead bytes (at least one transfer)
constexpr std::size_t kMaxEventsPerPacket = std::size_t{1} << 15;  // split huge windows
constexpr std::size_t kReaderBatchEvents = 4096;                   // bounded work per file read
constexpr std::int64_t kLateNs = 1'000'000;
// Bounded work per reactor wake, so the tick, the UART and the stop / signal handlers get
// their turn even when the host cannot keep up (deliveries still due continue in a posted
// handler, after the reactor has polled the other descriptors).
constexpr std::size_t kMaxDeliveriesPerWake = 8;
constexpr std::size_t kMaxReadsPerWake = 16;
// A capture chunk (~0.5 MB zstd → 1 MiB, ~1–2 ms to read, CRC and decompress in one go) is
// loaded ahead by io::CaptureReader::prefetch in steps of about this much work (≈ 50–150 µs),
// one step per posted handler, while the chunk before it is being delivered.
constexpr std::size_t kLoadStepBytes = std::size_t{64} << 10;

std::shared_ptr<spdlog::logger> logger() {
  auto l = spdlog::get("replay");
  if (!l) l = spdlog::stderr_color_mt("replay");
  return l;
}

[[noreturn]] void bad_file(const std::string& file, const std::string& what) {
  throw ConfigError(kKey, fmt::format("config: key '{}': replay file '{}': {}", kKey, file, what));
}

/// One-shot absolute CLOCK_MONOTONIC timerfd in a stream_descriptor.
class AbsTimer {
 public:
  using Handler = std::function<void()>;
  explicit AbsTimer(boost::asio::io_context& io) : sd_(io, make_fd()) {}
  ~AbsTimer() {
    boost::system::error_code ec;
    sd_.close(ec);  // we own the timerfd
  }
  AbsTimer(const AbsTimer&) = delete;
  AbsTimer& operator=(const AbsTimer&) = delete;

  void set_handler(Handler h) { handler_ = std::move(h); }
  /// Fires the handler once at (or, if already past, right after) `deadline_ns`.
  void arm(std::int64_t deadline_ns) {
    itimerspec spec{};
    const std::int64_t d = std::max<std::int64_t>(deadline_ns, 1);  // 0 would disarm
    spec.it_value.tv_sec = static_cast<time_t>(d / 1'000'000'000);
    spec.it_value.tv_nsec = static_cast<long>(d % 1'000'000'000);
    if (::timerfd_settime(sd_.native_handle(), TFD_TIMER_ABSTIME, &spec, nullptr) != 0)
      throw std::system_error(errno, std::generic_category(), "timerfd_settime(TFD_TIMER_ABSTIME)");
    armed_ = true;
    wait();
  }
  void disarm() {
    armed_ = false;
    itimerspec spec{};
    ::timerfd_settime(sd_.native_handle(), 0, &spec, nullptr);
    boost::system::error_code ec;
    sd_.cancel(ec);
  }

 private:
  static int make_fd() {
    const int fd = ::timerfd_create(CLOCK_MONOTONIC, TFD_NONBLOCK | TFD_CLOEXEC);
    if (fd < 0) throw std::system_error(errno, std::generic_category(), "timerfd_create(CLOCK_MONOTONIC)");
    return fd;
  }
  void wait() {
    if (waiting_) return;  // the pending wait sees the new deadline
    waiting_ = true;
    sd_.async_wait(boost::asio::posix::stream_descriptor::wait_read, [this](const boost::system::error_code& ec) {
      waiting_ = false;
      if (ec || !armed_) return;
      std::uint64_t expirations = 0;
      const ssize_t n = ::read(sd_.native_handle(), &expirations, sizeof expirations);
      if (n != static_cast<ssize_t>(sizeof expirations) || expirations == 0) {
        wait();  // spurious wake (EAGAIN): not expired yet
        return;
      }
      armed_ = false;
      if (handler_) handler_();
    });
  }
  boost::asio::posix::stream_descriptor sd_;
  Handler handler_;
  bool armed_ = false;
  bool waiting_ = false;
};

/// A transfer waiting in the read-ahead ring.
struct Slot {
  std::vector<std::byte> bytes;
  std::int64_t sched_key_ns = 0;  ///< offset from the origin in file time (before / speed), loops included
  std::uint64_t pass = 0;
  bool first_of_pass = false;
  std::int64_t gap_us = 0;  ///< first_of_pass: camera-time gap inserted before this pass
};

}  // namespace

struct ReplayCamera::Impl {
  Impl(boost::asio::io_context& io_, const ReplaySection& c, TraceRing& t)
      : io(io_), config(c), trace(t), timer(io_), stream(t, std::size_t{1} << 15) {}

  boost::asio::io_context& io;
  ReplaySection config;
  TraceRing& trace;
  AbsTimer timer;
  PacketHandler on_packet;
  StateHandler on_state;

  // source
  bool capture = false;
  std::unique_ptr<io::CaptureReader> cap;
  std::unique_ptr<io::EventReader> reader;
  io::TransferView view;            // capture read: copied into a slot (the ring outlives the view)
  std::size_t cap_errors_seen = 0;  // cap->errors() already reported (the reader is rewound per pass)
  bool may_block = true;            // start-up: chunk loads may run whole (later: prefetch steps)
  io::Batch batch;                  // event-file read buffer
  std::size_t batch_pos = 0;
  std::vector<events::Event> window;
  protocol::DavisWireEncoder encoder;
  std::int64_t t0_us = 0;  // first event of the file (event files: wire time base)
  bool have_t0 = false;
  std::int64_t batch_ns = 250'000;

  // pass bookkeeping (read side)
  std::uint64_t pass = 0;
  bool pass_started = false;  // read at least one item in this pass
  std::int64_t pass_first_key = 0;
  std::int64_t last_key = 0;  // newest key read in this pass (relative)
  std::uint64_t pass_items = 0;
  std::int64_t loop_base_ns = 0;  // key offset of the current pass
  std::int64_t next_gap_us = 0;
  bool exhausted = false;    // no more items will be read
  bool source_done = false;  // this pass's reader reached its end or a fault

  // ring
  std::vector<Slot> ring = std::vector<Slot>(kRingSlots);
  std::size_t head = 0, count = 0, ring_bytes = 0;
  bool refill_posted = false;
  bool continue_posted = false;
  bool prefetch_posted = false;

  // delivery: the host side of a transfer is DavisStream's, as for the real camera
  DavisStream stream;
  std::vector<std::byte> delivering;  // the slot's bytes, swapped out while they are handed on
  std::uint16_t width = 240, height = 180;
  bool geometry_known = false;  // the recording states its size
  std::int64_t origin = 0;
  std::int64_t scheduled = 0;
  std::int64_t shift_us = 0;                       // loop shift of decoded times (event files add t0 on top)
  std::int64_t pass_first_t = 0, pass_last_t = 0;  // device time of the pass (first event / newest timestamp)
  bool pass_has_first = false, pass_has_t = false;
  bool running = false;
  bool stopped = false;
  ReplayStats stats;

  // ---- reading -------------------------------------------------------------
  void open_source() {
    if (capture) {
      // A later pass rewinds the same reader: its buffers and zstd context are warm (a new
      // reader would allocate and first-touch ~3 MiB again on the reactor thread).
      if (cap)
        cap->seek_arrival(std::numeric_limits<std::int64_t>::min());
      else
        cap = std::make_unique<io::CaptureReader>(config.file);
      cap_errors_seen = cap->errors().size();
    } else {
      io::ReaderOptions o;
      o.batch_events = kReaderBatchEvents;
      reader = io::open_reader(config.file, o);
      batch.clear();
      batch_pos = 0;
    }
    encoder.reset_state();
    source_done = false;
  }

  void fault(const std::string& message) {
    ++stats.read_errors;
    stats.last_error = message;
    if (running)
      logger()->warn("replay: {} (everything before it was delivered; {})", message,
                     config.loop ? "starting the next pass" : "ending the replay");
  }

  /// Next event of an event file (false at the end or at a fault).
  bool next_event(events::Event& e) {
    while (batch_pos >= batch.events.size()) {
      if (source_done) return false;
      const io::ReadStatus st = reader->next(batch);
      batch_pos = 0;
      if (st == io::ReadStatus::kOk) continue;
      source_done = true;
      batch.clear();
      if (st == io::ReadStatus::kError)
        fault(reader->errors().empty() ? config.file + ": read error" : reader->errors().back().message());
      return false;
    }
    e = batch.events[batch_pos];
    return true;
  }

  /// Reads the next item of the current pass into `s` (bytes + relative key).
  bool read_item(Slot& s, std::int64_t& key) {
    if (capture) {
      if (source_done) return false;
      if (!cap->next_transfer_view(view)) {
        source_done = true;
        if (cap->errors().size() > cap_errors_seen) fault(cap->errors().back().message());
        cap_errors_seen = cap->errors().size();
        return false;
      }
      s.bytes.assign(view.bytes.begin(), view.bytes.end());  // into the slot's reused storage
      if (!pass_started) pass_first_key = view.arrival_ns;
      key = std::max(view.arrival_ns - pass_first_key, pass_started ? last_key : 0);
      return true;
    }
    events::Event e;
    if (!next_event(e)) return false;  // peek: batch_pos still points at e
    if (!have_t0) {
      t0_us = e.t_us;
      have_t0 = true;
    }
    const std::int64_t rel = std::max<std::int64_t>(e.t_us - t0_us, 0);
    const std::int64_t b_us = batch_ns / 1000;
    const std::int64_t k = rel / b_us;
    const std::int64_t end_us = t0_us + (k + 1) * b_us;
    window.clear();
    while (window.size() < kMaxEventsPerPacket && next_event(e) && e.t_us < end_us) {
      window.push_back(e);
      ++batch_pos;
    }
    // Device side: the window as DAVIS wire bytes, time rebased to the file's first event.
    for (auto& w : window) w.t_us = std::max<std::int64_t>(w.t_us - t0_us, 0);
    const std::span<const events::Event> in(window);
    std::size_t need = protocol::DavisWireEncoder::kMaxFixedWordsPerEvent * 2 * window.size() + 64;
    if (!window.empty()) need += encoder.time_bytes(window.front().t_us);
    s.bytes.resize(need);
    const auto r = encoder.encode(in, std::span<std::byte>(s.bytes.data(), s.bytes.size()));
    s.bytes.resize(r.bytes_written);
    key = std::max((end_us - t0_us) * 1000, pass_started ? last_key : 0);
    return true;
  }

  /// Ends the current pass; starts the next one when looping.
  bool next_pass() {
    if (!config.loop || !pass_started) return false;  // an empty pass would loop forever
    const std::int64_t gap_ns =
        capture ? (pass_items > 1 ? last_key / static_cast<std::int64_t>(pass_items - 1) : 1'000'000) : batch_ns;
    loop_base_ns += last_key + std::max<std::int64_t>(gap_ns, 1000);
    next_gap_us = std::max<std::int64_t>(gap_ns / 1000, 1);
    try {
      open_source();
    } catch (const std::exception& e) {
      fault(e.what());
      return false;
    }
    ++pass;
    pass_started = false;
    pass_items = 0;
    last_key = 0;
    return true;
  }

  /// True when the next capture read would have to load (the rest of) a chunk in one go.
  [[nodiscard]] bool read_would_block() const noexcept {
    return capture && !may_block && !source_done && !cap->next_ready();
  }

  /// Appends one item to the ring; false when the source is exhausted, or while the next
  /// capture chunk is still being prefetched (then the prefetch handler reads on).
  bool refill_one() {
    if (exhausted) return false;
    Slot& s = ring[(head + count) % ring.size()];
    std::int64_t key = 0;
    for (;;) {
      if (read_would_block()) {
        post_prefetch();
        return false;
      }
      if (read_item(s, key)) break;
      if (!next_pass()) {
        exhausted = true;
        return false;
      }
    }
    s.first_of_pass = !pass_started;
    s.gap_us = s.first_of_pass && pass > 0 ? next_gap_us : 0;
    s.pass = pass;
    s.sched_key_ns = loop_base_ns + key;
    pass_started = true;
    last_key = key;
    ++pass_items;
    ++count;
    ring_bytes += s.bytes.size();
    stream.reserve(s.bytes.size());  // grows only for a transfer bigger than all before it
    if (capture && !may_block && !source_done && !cap->prefetched()) post_prefetch();  // load the next chunk ahead
    return true;
  }

  /// Loads the next capture chunk one bounded step per handler (io::CaptureReader::prefetch),
  /// so the tick, UART and signal handlers run between steps. Once it is in, the reading (and
  /// a delivery that waited for it) goes on.
  void post_prefetch() {
    if (prefetch_posted || !capture || exhausted) return;
    prefetch_posted = true;
    boost::asio::post(io, [this] {
      prefetch_posted = false;
      if (stopped) return;
      if (cap->prefetch(kLoadStepBytes)) {
        post_prefetch();
        return;
      }
      if (count == 0) {
        if (running && !continue_posted) on_timer();  // a delivery waits for this chunk: nothing is armed
      } else if (count < ring.size() / 2) {
        post_refill();
      }
    });
  }

  /// Reads ahead until the ring is full, or at most `max_items` items.
  void refill(std::size_t max_items = kRingSlots) {
    for (std::size_t i = 0; i < max_items && count < ring.size() && (ring_bytes < kRingBytes || count == 0); ++i)
      if (!refill_one()) break;
  }

  void post_refill() {
    if (refill_posted || exhausted) return;
    refill_posted = true;
    boost::asio::post(io, [this] {
      refill_posted = false;
      if (stopped) return;
      refill(kMaxReadsPerWake);
      // The rest after the other ready handlers (while a chunk loads, its handler re-posts this).
      if (count < ring.size() / 2 && !read_would_block()) post_refill();
    });
  }

  // ---- delivery ------------------------------------------------------------
  [[nodiscard]] std::int64_t sched_ns(const Slot& s) const noexcept {
    return origin + static_cast<std::int64_t>(std::ceil(static_cast<double>(s.sched_key_ns) / config.speed));
  }

  void arm() {
    if (!running) return;
    if (count == 0) refill(kMaxReadsPerWake);
    if (count == 0) return;  // finished, or a chunk is being prefetched (its handler comes back here)
    timer.arm(sched_ns(ring[head]));
  }

  void on_timer() {
    if (!running) return;
    // Deliver what is due, at most kMaxDeliveriesPerWake per wake (each packet stamped when it
    // is handed on); a backlog continues in a posted handler, which asio runs after the
    // reactor has polled the other descriptors (tick timerfd, UART, signals). Transfers due longer ago than the
    // estimator's window are shed unread by the stream (DavisStream, ShedConfig).
    bool backlog = true;
    for (std::size_t i = 0; i < kMaxDeliveriesPerWake; ++i) {
      if (count == 0) refill(kMaxReadsPerWake);
      if (count == 0 || !running || sched_ns(ring[head]) > monotonic_ns()) {
        backlog = false;
        break;
      }
      deliver();
    }
    if (backlog && running) {
      post_continue();  // still due: continue after the other ready handlers (no timerfd syscall)
    } else {
      arm();
    }
    if (count < ring.size() / 2) post_refill();
  }

  void post_continue() {
    if (continue_posted) return;
    continue_posted = true;
    boost::asio::post(io, [this] {
      continue_posted = false;
      if (!stopped) on_timer();
    });
  }

  void deliver() {
    Slot& s = ring[head];
    scheduled = sched_ns(s);
    // Host side: the transfer lands now.
    const std::int64_t arrival = monotonic_ns();
    const std::int64_t late = arrival - scheduled;
    stats.max_late_ns = std::max(stats.max_late_ns, late);
    if (late > kLateNs) ++stats.late;
    if (s.first_of_pass) {
      ++stats.passes_started;
      if (s.pass > 0) {
        if (pass_has_t) shift_us += pass_last_t - pass_first_t;
        shift_us += s.gap_us;
        stream.restart_decoder();
      }
      stream.set_time_offset_us(shift_us + (capture ? 0 : t0_us));
      pass_has_first = pass_has_t = false;
    }
    delivering.swap(s.bytes);
    ++stats.transfers;
    ring_bytes -= delivering.size();
    head = (head + 1) % ring.size();
    --count;
    if (count == 0) refill(kMaxReadsPerWake);  // so finished() is exact when the last packet is handed on
    const bool newer_due = count > 0 && sched_ns(ring[head]) <= arrival;  // supersedes this one if it is stale
    (void)stream.on_transfer(DavisTransferStatus::kCompleted, delivering, arrival, scheduled, newer_due);
    // The pass's device-time span, shed transfers included (the decoder's newest timestamp).
    const std::int64_t t = stream.decoder_time_us();
    if (!pass_has_first) {
      pass_first_t = t;
      pass_has_first = true;
    }
    pass_last_t = pass_has_t ? std::max(pass_last_t, t) : t;
    pass_has_t = true;
  }

  /// The stream's packet handler: notes the pass's first event time, hands the packet on.
  void on_stream_packet(const events::EventPacket& p) {
    if (!pass_has_first) {
      pass_first_t = p.events.front().t_us - stream.time_offset_us();
      pass_has_first = true;
    }
    if (on_packet) on_packet(p);
  }
};

ReplayCamera::ReplayCamera(boost::asio::io_context& io, const ReplaySection& config, TraceRing& trace)
    : impl_(std::make_unique<Impl>(io, config, trace)) {
  Impl& m = *impl_;
  if (config.file.empty()) bad_file(config.file, "no file given");
  if (!(config.speed > 0.0)) throw ConfigError("camera.replay.speed", "config: key 'camera.replay.speed': must be > 0");
  m.batch_ns = std::max<std::int64_t>(static_cast<std::int64_t>(std::llround(config.batch_us * 1000.0)), 1000);
  try {
    m.capture = io::detect_format(config.file) == io::Format::kCapture;
    m.open_source();
  } catch (const ConfigError&) {
    throw;
  } catch (const std::exception& e) {
    bad_file(config.file, e.what());
  }
  if (m.capture) {
    m.width = m.cap->header().width;
    m.height = m.cap->header().height;
    m.geometry_known = m.width > 0 && m.height > 0;
  } else if (m.reader->info().geometry_known) {
    m.width = m.reader->info().geometry.width;
    m.height = m.reader->info().geometry.height;
    m.geometry_known = true;
  } else {
    m.width = m.height = 4096;  // unknown: keep every 12-bit address (the estimator drops what lies outside)
  }
  m.stream.reset(m.width, m.height);
  m.stream.set_packet_handler([&m](const events::EventPacket& p) { m.on_stream_packet(p); });
  // Read ahead now, so a file that is bad before its first packet fails at start-up
  // (an empty pass never starts another one, so this cannot loop).
  m.refill_one();
  if (m.count == 0) {
    if (!m.stats.last_error.empty()) bad_file(config.file, m.stats.last_error);
    bad_file(config.file, m.capture ? "the capture holds no transfers" : "the recording holds no events");
  }
  m.refill();
  m.may_block = false;  // from now on a chunk is loaded ahead in bounded steps
  m.timer.set_handler([&m] { m.on_timer(); });
}

ReplayCamera::~ReplayCamera() = default;

void ReplayCamera::start(PacketHandler on_packet, StateHandler on_state) {
  Impl& m = *impl_;
  m.on_packet = std::move(on_packet);
  m.on_state = std::move(on_state);
  m.running = true;
  m.stopped = false;
  m.origin = monotonic_ns();
  if (m.capture) m.post_prefetch();  // the chunk after the one read ahead at start-up
  if (m.on_state)
    m.on_state(true, fmt::format("replay of '{}' ({}, speed {}, {})", m.config.file,
                                 m.capture ? "capture: original USB transfers and arrival times"
                                           : fmt::format("{:.0f} us packets, DAVIS wire bytes", m.config.batch_us),
                                 m.config.speed, m.config.loop ? "looping" : "once"));
  m.arm();
}

void ReplayCamera::stop() {
  Impl& m = *impl_;
  m.running = false;
  m.stopped = true;
  m.timer.disarm();
}

std::optional<events::SensorGeometry> ReplayCamera::geometry() const {
  if (!impl_->geometry_known) return std::nullopt;
  return events::SensorGeometry{impl_->width, impl_->height};
}

bool ReplayCamera::finished() const noexcept { return impl_->exhausted && impl_->count == 0; }
bool ReplayCamera::connected() const noexcept { return impl_->running; }
CameraCounters ReplayCamera::counters() const noexcept { return impl_->stream.counters(); }
void ReplayCamera::set_raw_tap(RawHandler tap) { impl_->stream.set_raw_tap(std::move(tap)); }
void ReplayCamera::set_shedding(const ShedConfig& c) noexcept { impl_->stream.set_shedding(c); }
const DavisStream& ReplayCamera::stream() const noexcept { return impl_->stream; }
const ReplayStats& ReplayCamera::stats() const noexcept { return impl_->stats; }
std::optional<std::string> ReplayCamera::input_fault() const {
  if (impl_->stats.read_errors == 0) return std::nullopt;
  return impl_->stats.last_error;
}
bool ReplayCamera::from_capture() const noexcept { return impl_->capture; }
std::int64_t ReplayCamera::current_scheduled_ns() const noexcept { return impl_->scheduled; }
std::int64_t ReplayCamera::origin_ns() const noexcept { return impl_->origin; }

}  // namespace horizon::runtime
