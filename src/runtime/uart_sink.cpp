// UartSink: async serial writes with a drop-older queue, telemetry read-back,
// reopen with back-off. See uart_sink.hpp.
#include "horizon/runtime/uart_sink.hpp"

#include <algorithm>
#include <boost/asio/read.hpp>
#include <boost/asio/write.hpp>

#include "horizon/runtime/clock.hpp"
#include "horizon/runtime/serial_error.hpp"

namespace horizon::runtime {
namespace {
/// Errors after which the same operation can simply be issued again.
bool is_transient(const boost::system::error_code& ec) {
  return ec == boost::asio::error::interrupted || ec == boost::asio::error::try_again ||
         ec == boost::asio::error::would_block;
}
}  // namespace

namespace asio = boost::asio;

UartSink::UartSink(asio::io_context& io, UartSinkConfig config)
    : config_(std::move(config)), port_(io), reopen_timer_(io), backoff_(config_.reopen_initial) {
  const std::size_t cap = std::max<std::size_t>(config_.max_raw_bytes, protocol::MotorFrameCodec::kSize);
  in_flight_.reserve(cap);
  pending_.reserve(cap);
  rx_buf_.resize(512);
}

UartSink::~UartSink() { stop(); }

void UartSink::start() {
  running_ = true;
  backoff_ = config_.reopen_initial;
  try_open();
}

void UartSink::stop() {
  running_ = false;
  reopen_timer_.cancel();
  boost::system::error_code ignored;
  port_.close(ignored);
  ++epoch_;
  writing_ = false;
  has_pending_ = false;
}

void UartSink::try_open() {
  if (!running_) {
    return;
  }
  boost::system::error_code ec;
  port_.open(config_.device, ec);  // asio puts the tty in raw mode (cfmakeraw)
  if (!ec) {
    using asio::serial_port_base;
    port_.set_option(serial_port_base::baud_rate(config_.baud), ec);
    if (!ec) port_.set_option(serial_port_base::character_size(8), ec);
    if (!ec) port_.set_option(serial_port_base::parity(serial_port_base::parity::none), ec);
    if (!ec) port_.set_option(serial_port_base::stop_bits(serial_port_base::stop_bits::one), ec);
    if (!ec) port_.set_option(serial_port_base::flow_control(serial_port_base::flow_control::none), ec);
    if (ec) {
      boost::system::error_code ignored;
      port_.close(ignored);
    }
  }
  if (ec) {
    ++counters_.open_failures;
    if (on_link_) {
      on_link_(false, static_cast<std::error_code>(ec));
    }
    schedule_reopen();
    return;
  }
  ++counters_.opens;
  ++epoch_;
  backoff_ = config_.reopen_initial;
  parser_.drop_partial();
  if (on_link_) {
    on_link_(true, {});
  }
  start_read();
  if (has_pending_ && !writing_) {
    has_pending_ = false;
    in_flight_.swap(pending_);
    start_write();
  }
}

void UartSink::schedule_reopen() {
  if (!running_) {
    return;
  }
  reopen_timer_.expires_after(backoff_);
  backoff_ = std::min(backoff_ * 2, config_.reopen_max);
  std::weak_ptr<int> alive = alive_;
  reopen_timer_.async_wait([this, alive](const boost::system::error_code& ec) {
    if (alive.expired() || ec == asio::error::operation_aborted) {
      return;
    }
    try_open();
  });
}

void UartSink::fail(std::error_code ec) {
  if (!port_.is_open()) {
    return;
  }
  boost::system::error_code ignored;
  port_.close(ignored);
  ++epoch_;
  ++counters_.disconnects;
  writing_ = false;
  has_pending_ = false;  // stale commands must not fly after a reconnect
  if (on_link_) {
    on_link_(false, ec);
  }
  schedule_reopen();
}

void UartSink::send(const protocol::MotorCommand& command) { send_frame(protocol::make_motor_frame(command, seq_)); }

void UartSink::send_frame(const protocol::MotorFrame& frame) {
  seq_ = static_cast<std::uint8_t>(frame.seq + 1U);
  ++counters_.frames_sent;
  const auto bytes = protocol::encode_motor_frame(frame);
  enqueue(std::span<const std::uint8_t>(bytes.bytes, bytes.size()));
}

std::error_code UartSink::send_raw(std::span<const std::uint8_t> bytes) {
  if (bytes.size() > in_flight_.capacity()) {
    ++counters_.dropped_too_large;
    return SerialError::kFrameTooLarge;
  }
  if (!port_.is_open()) {
    ++counters_.dropped_closed;
    return SerialError::kNotOpen;
  }
  enqueue(bytes);
  return {};
}

void UartSink::enqueue(std::span<const std::uint8_t> bytes) {
  if (!port_.is_open()) {
    ++counters_.dropped_closed;
    return;
  }
  if (!writing_) {
    in_flight_.assign(bytes.begin(), bytes.end());  // within reserved capacity: no allocation
    start_write();
    return;
  }
  if (has_pending_) {
    ++counters_.dropped_older;
  }
  pending_.assign(bytes.begin(), bytes.end());
  has_pending_ = true;
}

void UartSink::start_write() {
  writing_ = true;
  const std::uint64_t epoch = epoch_;
  std::weak_ptr<int> alive = alive_;
  asio::async_write(port_, asio::buffer(in_flight_),
                    [this, alive, epoch](const boost::system::error_code& ec, std::size_t n) {
                      if (alive.expired() || epoch != epoch_) {
                        return;
                      }
                      writing_ = false;
                      if (ec && is_transient(ec)) {
                        // EINTR/EAGAIN (seen on io_uring with ptys): not a link
                        // failure; write the rest of the frame again.
                        in_flight_.erase(in_flight_.begin(), in_flight_.begin() + static_cast<std::ptrdiff_t>(n));
                        if (!in_flight_.empty()) {
                          start_write();
                          return;
                        }
                      } else if (ec) {
                        fail(static_cast<std::error_code>(ec));
                        return;
                      }
                      ++counters_.writes_completed;
                      counters_.bytes_written += n;
                      if (has_pending_) {
                        has_pending_ = false;
                        in_flight_.swap(pending_);
                        start_write();
                      }
                    });
}

void UartSink::start_read() {
  const std::uint64_t epoch = epoch_;
  std::weak_ptr<int> alive = alive_;
  port_.async_read_some(
      asio::buffer(rx_buf_), [this, alive, epoch](const boost::system::error_code& ec, std::size_t n) {
        if (alive.expired() || epoch != epoch_) {
          return;
        }
        if (ec && is_transient(ec)) {
          start_read();
          return;
        }
        if (ec) {
          // EIO when the other end of a pty/USB-serial goes away; EOF likewise.
          fail(static_cast<std::error_code>(ec));
          return;
        }
        counters_.bytes_read += n;
        const std::int64_t now = monotonic_ns();
        parser_.feed(std::span<const std::uint8_t>(rx_buf_.data(), n), [&](const protocol::TelemetryFrame& f) {
          ++counters_.telemetry_frames;
          last_ = TelemetrySample{f, now};
          if (on_telemetry_) {
            on_telemetry_(*last_);
          }
        });
        start_read();
      });
}

}  // namespace horizon::runtime
