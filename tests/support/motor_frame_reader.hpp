// tests/support/motor_frame_reader.hpp — the flight controller's end of the daemon's UART in the
// daemon tests: a thread reads the master side of the pty the daemon writes to, parses every
// MotorFrame and hands each, with its arrival time (CLOCK_MONOTONIC ns), to a callback, holding
// the caller's mutex while it does.
#pragma once

#include <poll.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <cstdint>
#include <functional>
#include <mutex>
#include <span>
#include <thread>

#include "horizon/protocol/frame_parser.hpp"
#include "horizon/protocol/motor_frame.hpp"
#include "horizon/runtime/clock.hpp"

namespace horizon::test {

class MotorFrameReader {
 public:
  using OnFrame = std::function<void(const protocol::MotorFrame&, std::int64_t arrival_ns)>;

  /// Starts reading `master` (a pty's master side; the reader does not close it).
  MotorFrameReader(int master, std::mutex& mu, OnFrame on_frame)
      : thread_([this, master, &mu, on_frame = std::move(on_frame)] { run(master, mu, on_frame); }) {}
  ~MotorFrameReader() { stop(); }
  MotorFrameReader(const MotorFrameReader&) = delete;
  MotorFrameReader& operator=(const MotorFrameReader&) = delete;

  /// Ends the thread (the frames read so far have been handed over).
  void stop() {
    stop_ = true;
    if (thread_.joinable()) thread_.join();
  }

 private:
  void run(int master, std::mutex& mu, const OnFrame& on_frame) {
    protocol::FrameParser<protocol::MotorFrameCodec> parser;
    std::uint8_t buf[4096];
    while (!stop_) {
      pollfd p{master, POLLIN, 0};
      if (::poll(&p, 1, 20) <= 0) continue;
      const ssize_t n = ::read(master, buf, sizeof buf);
      if (n <= 0) {
        if ((p.revents & POLLHUP) != 0) std::this_thread::sleep_for(std::chrono::milliseconds(1));  // no writer yet
        continue;
      }
      const std::int64_t now = runtime::monotonic_ns();
      const std::lock_guard lock(mu);
      parser.feed(std::span<const std::uint8_t>(buf, static_cast<std::size_t>(n)),
                  [&](const protocol::MotorFrame& f) { on_frame(f, now); });
    }
  }

  std::atomic<bool> stop_{false};  // before thread_: set before the thread starts
  std::thread thread_;
};

}  // namespace horizon::test
