// horizon/runtime/reactor.hpp — the daemon's single event loop.
//
// One thread, one boost::asio::io_context. The backend is chosen at build
// time: epoll (default) or io_uring (-DHORIZON_IO_URING=ON defines
// BOOST_ASIO_HAS_IO_URING + BOOST_ASIO_DISABLE_EPOLL). Everything the daemon
// does — USB, UART, SPI, the 1 kHz tick, signals — is a handler on this loop.
// Not thread-safe except post()/stop() (as io_context).
#pragma once

#include <boost/asio/io_context.hpp>
#include <memory>
#include <string_view>

namespace horizon::runtime {

class Reactor {
 public:
  /// Creates the io_context. On the io_uring build, throws std::runtime_error
  /// saying io_uring could not be initialised (and naming the epoll build) when
  /// the kernel refuses it.
  Reactor();
  ~Reactor();
  Reactor(const Reactor&) = delete;
  Reactor& operator=(const Reactor&) = delete;

  [[nodiscard]] boost::asio::io_context& io() noexcept { return *io_; }
  /// "epoll" or "io_uring" (compile-time choice).
  [[nodiscard]] static std::string_view backend_name() noexcept;

  /// Runs handlers until stop() or until no work is left. Returns handlers run.
  std::size_t run();
  /// Runs for at most `ns` nanoseconds of wall time (tests).
  std::size_t run_for_ns(std::int64_t ns);
  void stop() noexcept { io_->stop(); }

 private:
  std::unique_ptr<boost::asio::io_context> io_;
};

}  // namespace horizon::runtime
