// src/runtime/reactor.cpp — io_context creation with a clear io_uring failure message.
#include "horizon/runtime/reactor.hpp"

#include <chrono>
#include <stdexcept>
#include <string>
#include <system_error>

namespace horizon::runtime {

Reactor::Reactor() {
  try {
    io_ = std::make_unique<boost::asio::io_context>(1);
  } catch (const std::exception& e) {
#if defined(HORIZON_IO_URING)
    throw std::runtime_error(std::string("io_uring could not be initialised (") + e.what() +
                             "); this horizon was built with -DHORIZON_IO_URING=ON — use the epoll build "
                             "(configure without -DHORIZON_IO_URING) or allow io_uring "
                             "(sysctl kernel.io_uring_disabled=0, seccomp profile)");
#else
    throw std::runtime_error(std::string("cannot create the event loop (epoll): ") + e.what());
#endif
  }
}

Reactor::~Reactor() = default;

std::string_view Reactor::backend_name() noexcept {
#if defined(BOOST_ASIO_HAS_IO_URING_AS_DEFAULT)
  return "io_uring";
#elif defined(BOOST_ASIO_HAS_EPOLL)
  return "epoll";
#else
  return "select";
#endif
}

std::size_t Reactor::run() {
  io_->restart();
  return io_->run();
}

std::size_t Reactor::run_for_ns(std::int64_t ns) {
  io_->restart();
  return io_->run_for(std::chrono::nanoseconds(ns));
}

}  // namespace horizon::runtime
