// horizon/runtime/tick_timer.hpp — periodic absolute CLOCK_MONOTONIC timerfd.
//
// A timerfd armed with TFD_TIMER_ABSTIME at first_ns + k·period_ns, wrapped in
// an asio::posix::stream_descriptor. Each wake reads the 8-byte expiration
// count; a count above 1 means the loop was late and the extra expirations are
// added to missed(). The handler gets the deadline of the newest expiration and
// the count. No allocation per tick after the first wait. Reactor thread only.
#pragma once

#include <boost/asio/io_context.hpp>
#include <boost/asio/posix/stream_descriptor.hpp>
#include <cstdint>
#include <functional>

namespace horizon::runtime {

class TickTimer {
 public:
  /// handler(deadline_ns, wake_ns, expirations)
  using Handler = std::function<void(std::int64_t deadline_ns, std::int64_t wake_ns, std::uint64_t expirations)>;

  /// Creates the timerfd; throws std::system_error (naming timerfd_create) on failure.
  TickTimer(boost::asio::io_context& io, std::int64_t period_ns);
  ~TickTimer();
  TickTimer(const TickTimer&) = delete;
  TickTimer& operator=(const TickTimer&) = delete;

  /// Arms the timer: first expiry at absolute `first_ns` (CLOCK_MONOTONIC), then
  /// every period. first_ns ≤ 0 means "now + one period".
  void start(Handler handler, std::int64_t first_ns = 0);
  /// Disarms and cancels the pending wait.
  void stop();

  [[nodiscard]] std::int64_t period_ns() const noexcept { return period_ns_; }
  /// Wakes handled.
  [[nodiscard]] std::uint64_t wakes() const noexcept { return wakes_; }
  /// Expirations seen (sum of counts).
  [[nodiscard]] std::uint64_t expirations() const noexcept { return expirations_; }
  /// Expirations beyond one per wake: ticks the loop missed.
  [[nodiscard]] std::uint64_t missed() const noexcept { return expirations_ - wakes_; }

 private:
  void arm_wait();
  void on_ready();

  boost::asio::posix::stream_descriptor sd_;
  std::int64_t period_ns_;
  std::int64_t first_ns_ = 0;
  Handler handler_;
  std::uint64_t wakes_ = 0;
  std::uint64_t expirations_ = 0;
  bool running_ = false;
};

}  // namespace horizon::runtime
