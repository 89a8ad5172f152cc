// src/runtime/tick_timer.cpp — timerfd wrapped in an asio stream_descriptor.
#include "horizon/runtime/tick_timer.hpp"

#include <sys/timerfd.h>
#include <unistd.h>

#include <cerrno>
#include <system_error>

#include "horizon/runtime/clock.hpp"

namespace horizon::runtime {
namespace {
int make_timerfd() {
  const int fd = ::timerfd_create(CLOCK_MONOTONIC, TFD_NONBLOCK | TFD_CLOEXEC);
  if (fd < 0) throw std::system_error(errno, std::generic_category(), "timerfd_create(CLOCK_MONOTONIC)");
  return fd;
}
timespec to_timespec(std::int64_t ns) {
  timespec ts{};
  ts.tv_sec = static_cast<time_t>(ns / 1'000'000'000);
  ts.tv_nsec = static_cast<long>(ns % 1'000'000'000);
  return ts;
}
}  // namespace

TickTimer::TickTimer(boost::asio::io_context& io, std::int64_t period_ns)
    : sd_(io, make_timerfd()), period_ns_(period_ns > 0 ? period_ns : 1'000'000) {}

TickTimer::~TickTimer() {
  boost::system::error_code ec;
  sd_.close(ec);  // we own the timerfd
}

void TickTimer::start(Handler handler, std::int64_t first_ns) {
  handler_ = std::move(handler);
  first_ns_ = first_ns > 0 ? first_ns : monotonic_ns() + period_ns_;
  itimerspec spec{};
  spec.it_interval = to_timespec(period_ns_);
  spec.it_value = to_timespec(first_ns_);
  if (::timerfd_settime(sd_.native_handle(), TFD_TIMER_ABSTIME, &spec, nullptr) != 0)
    throw std::system_error(errno, std::generic_category(), "timerfd_settime(TFD_TIMER_ABSTIME)");
  running_ = true;
  arm_wait();
}

void TickTimer::stop() {
  running_ = false;
  itimerspec spec{};
  ::timerfd_settime(sd_.native_handle(), 0, &spec, nullptr);
  boost::system::error_code ec;
  sd_.cancel(ec);
}

void TickTimer::arm_wait() {
  sd_.async_wait(boost::asio::posix::stream_descriptor::wait_read, [this](const boost::system::error_code& ec) {
    if (ec || !running_) return;
    on_ready();
  });
}

void TickTimer::on_ready() {
  std::uint64_t count = 0;
  const ssize_t n = ::read(sd_.native_handle(), &count, sizeof count);
  if (n == static_cast<ssize_t>(sizeof count) && count > 0) {
    const std::int64_t wake_ns = monotonic_ns();
    ++wakes_;
    expirations_ += count;
    const std::int64_t deadline = first_ns_ + static_cast<std::int64_t>(expirations_ - 1) * period_ns_;
    if (handler_) handler_(deadline, wake_ns, count);
  }
  // EAGAIN (spurious wake) or after a tick: wait again.
  if (running_) arm_wait();
}

}  // namespace horizon::runtime
