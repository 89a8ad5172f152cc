// horizon/runtime/uart_sink.hpp — motor frames to the flight controller over UART.
//
// Owns a boost::asio::serial_port on the daemon's io_context (raw 8N1,
// default 921600 baud). send() never blocks: one frame is in flight, one waits;
// a newer command replaces the waiting one (the older is dropped and counted).
// Telemetry coming back is parsed with protocol::FrameParser and handed to a
// callback. EIO/EOF/any port error closes the port, reports the link down (the
// FC fails safe on its own within its 20 ms timeout) and reopens with
// exponential back-off. Single-threaded: call only from the io_context's thread.
// Wire format: docs/protocol.md.
#pragma once

#include <boost/asio/io_context.hpp>
#include <boost/asio/serial_port.hpp>
#include <boost/asio/steady_timer.hpp>
#include <chrono>
#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <system_error>
#include <vector>

#include "horizon/protocol/frame_parser.hpp"
#include "horizon/protocol/motor_command.hpp"
#include "horizon/protocol/motor_frame.hpp"
#include "horizon/protocol/telemetry_frame.hpp"

namespace horizon::runtime {

struct UartSinkConfig {
  std::string device;  ///< e.g. /dev/ttyAMA1, /dev/serial/by-id/..., a pty
  unsigned baud = 921'600;
  std::chrono::milliseconds reopen_initial{20};  ///< first back-off after a failure
  std::chrono::milliseconds reopen_max{1000};    ///< back-off ceiling
  std::size_t max_raw_bytes = 4096;              ///< largest send_raw() payload
};

struct UartSinkCounters {
  std::uint64_t frames_sent = 0;       ///< frames handed to send()/send_frame()
  std::uint64_t writes_completed = 0;  ///< buffers fully written to the port
  std::uint64_t bytes_written = 0;
  std::uint64_t dropped_older = 0;   ///< waiting frames replaced by a newer one
  std::uint64_t dropped_closed = 0;  ///< sends while the port was closed
  std::uint64_t dropped_too_large = 0;
  std::uint64_t bytes_read = 0;
  std::uint64_t telemetry_frames = 0;
  std::uint64_t opens = 0;  ///< successful opens
  std::uint64_t open_failures = 0;
  std::uint64_t disconnects = 0;  ///< port errors that closed an open port
};

/// One telemetry frame and the host time it was read [ns, CLOCK_MONOTONIC].
struct TelemetrySample {
  protocol::TelemetryFrame frame;
  std::int64_t host_ns = 0;
};

class UartSink {
 public:
  using TelemetryHandler = std::function<void(const TelemetrySample&)>;
  /// up = true after an open, false after a failure (ec says why).
  using LinkHandler = std::function<void(bool up, std::error_code ec)>;

  UartSink(boost::asio::io_context& io, UartSinkConfig config);
  ~UartSink();
  UartSink(const UartSink&) = delete;
  UartSink& operator=(const UartSink&) = delete;

  /// Opens the port now; on failure, retries with back-off. Never throws for
  /// device errors (reported through the link handler and counters).
  void start();
  /// Closes the port and cancels retries; pending handlers become no-ops.
  void stop();

  /// Encodes a controller command with the next sequence number and queues it.
  void send(const protocol::MotorCommand& command);
  /// Queues a frame as given (its seq is kept).
  void send_frame(const protocol::MotorFrame& frame);
  /// Queues raw bytes (tests, fault injection); same drop-older queue.
  [[nodiscard]] std::error_code send_raw(std::span<const std::uint8_t> bytes);

  void on_telemetry(TelemetryHandler handler) { on_telemetry_ = std::move(handler); }
  void on_link(LinkHandler handler) { on_link_ = std::move(handler); }

  [[nodiscard]] bool is_open() const noexcept { return port_.is_open(); }
  [[nodiscard]] bool write_in_flight() const noexcept { return writing_; }
  [[nodiscard]] const UartSinkCounters& counters() const noexcept { return counters_; }
  [[nodiscard]] const protocol::ParserCounters& telemetry_parser_counters() const noexcept {
    return parser_.counters();
  }
  [[nodiscard]] const std::optional<TelemetrySample>& last_telemetry() const noexcept { return last_; }
  [[nodiscard]] const UartSinkConfig& config() const noexcept { return config_; }
  [[nodiscard]] std::uint8_t next_seq() const noexcept { return seq_; }

 private:
  void try_open();
  void schedule_reopen();
  void fail(std::error_code ec);
  void enqueue(std::span<const std::uint8_t> bytes);
  void start_write();
  void start_read();

  UartSinkConfig config_;
  boost::asio::serial_port port_;
  boost::asio::steady_timer reopen_timer_;
  std::chrono::milliseconds backoff_;
  std::shared_ptr<int> alive_ = std::make_shared<int>(0);
  std::uint64_t epoch_ = 0;  // bumps on every close; stale handlers compare it
  bool running_ = false;
  bool writing_ = false;
  bool has_pending_ = false;
  std::vector<std::uint8_t> in_flight_;
  std::vector<std::uint8_t> pending_;
  std::vector<std::uint8_t> rx_buf_;
  std::uint8_t seq_ = 0;
  protocol::FrameParser<protocol::TelemetryFrameCodec> parser_;
  std::optional<TelemetrySample> last_;
  UartSinkCounters counters_;
  TelemetryHandler on_telemetry_;
  LinkHandler on_link_;
};

}  // namespace horizon::runtime
