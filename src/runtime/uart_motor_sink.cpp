// src/runtime/uart_motor_sink.cpp — traced adapter over UartSink.
#include "horizon/runtime/uart_motor_sink.hpp"

#include <boost/asio/post.hpp>

#include "horizon/protocol/motor_frame.hpp"
#include "horizon/runtime/clock.hpp"

namespace horizon::runtime {
namespace {
UartSinkConfig sink_config(const UartSection& u) {
  UartSinkConfig c;
  c.device = u.device;
  c.baud = u.baud;
  c.reopen_initial = std::chrono::milliseconds(static_cast<long>(u.reopen_min_s * 1000.0));
  c.reopen_max = std::chrono::milliseconds(static_cast<long>(u.reopen_max_s * 1000.0));
  return c;
}
}  // namespace

UartMotorSink::UartMotorSink(boost::asio::io_context& io, const UartSection& config, TraceRing& trace)
    : io_(io), trace_(trace), sink_(io, sink_config(config)) {
  sink_.on_telemetry([this](const TelemetrySample& s) {
    trace_.record(Stage::kTelemetryRx, 0, s.host_ns, monotonic_ns(), s.frame.last_seq);
  });
  sink_.on_link([this](bool up, std::error_code ec) {
    if (link_handler_) link_handler_(up, ec);
  });
}

UartMotorSink::~UartMotorSink() = default;

void UartMotorSink::start() { sink_.start(); }
void UartMotorSink::stop() { sink_.stop(); }

void UartMotorSink::send(const protocol::MotorCommand& cmd, std::uint64_t packet_id) noexcept {
  check_completion();
  protocol::MotorFrame frame;
  {
    ScopedSpan span(trace_, Stage::kFrameEncode, packet_id);
    frame = protocol::make_motor_frame(cmd, seq_++);
  }
  const std::int64_t begin = monotonic_ns();
  const std::uint64_t before = sink_.counters().writes_completed;
  sink_.send_frame(frame);
  trace_.record(Stage::kUartSubmit, packet_id, begin, monotonic_ns(), frame.seq);
  if (!watching_ && sink_.is_open()) {
    watching_ = true;
    watch_packet_ = packet_id;
    watch_begin_ns_ = begin;
    watch_target_ = before + 1;
    std::weak_ptr<int> alive = alive_;
    boost::asio::post(io_, [this, alive] {
      if (alive.lock()) check_completion();
    });
  }
}

void UartMotorSink::check_completion() noexcept {
  if (!watching_) return;
  if (sink_.counters().writes_completed >= watch_target_) {
    trace_.record(Stage::kUartComplete, watch_packet_, watch_begin_ns_, monotonic_ns());
    ++traced_completions_;
    watching_ = false;
  } else if (!sink_.is_open()) {
    watching_ = false;
  }
}

SinkCounters UartMotorSink::counters() const noexcept {
  const auto& c = sink_.counters();
  SinkCounters s;
  s.commands = c.frames_sent;
  s.dropped = c.dropped_older + c.dropped_closed;
  s.writes_completed = c.writes_completed;
  s.disconnects = c.disconnects;
  s.telemetry = c.telemetry_frames;
  return s;
}

}  // namespace horizon::runtime
