// tests/support/pty.hpp — pseudo-terminals standing in for the flight controller's UART.
//
// open_raw_pty() opens one with the slave side in raw mode (no echo, no line
// editing, 8-bit clean: what the UART sink expects of a serial port), and
// DrainedPty adds a thread that reads and discards whatever the daemon writes to
// the master side, a flight controller that never answers.
#pragma once

#include <fcntl.h>
#include <pty.h>
#include <termios.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <string>
#include <thread>

namespace horizon::test {

/// Opens a pty, its slave side raw and its master side non-blocking; false when none is available.
inline bool open_raw_pty(int& master, int& slave, std::string& slave_name) {
  char name[256] = {};
  if (::openpty(&master, &slave, name, nullptr, nullptr) != 0) return false;
  termios t{};
  ::tcgetattr(slave, &t);
  ::cfmakeraw(&t);
  ::tcsetattr(slave, TCSANOW, &t);
  ::fcntl(master, F_SETFL, ::fcntl(master, F_GETFL) | O_NONBLOCK);
  slave_name = name;
  return true;
}

/// A raw pty whose master side a thread drains; name() is "" when no pty is available.
class DrainedPty {
 public:
  DrainedPty() {
    if (!open_raw_pty(master_, slave_, name_)) return;
    drain_ = std::thread([this] {
      char buf[4096];
      while (draining_)
        if (::read(master_, buf, sizeof buf) <= 0) std::this_thread::sleep_for(std::chrono::microseconds(200));
    });
  }
  ~DrainedPty() {
    draining_ = false;
    if (drain_.joinable()) drain_.join();
    if (master_ >= 0) ::close(master_);
    if (slave_ >= 0) ::close(slave_);
  }
  DrainedPty(const DrainedPty&) = delete;
  DrainedPty& operator=(const DrainedPty&) = delete;
  [[nodiscard]] const std::string& name() const { return name_; }

 private:
  int master_ = -1, slave_ = -1;
  std::string name_;
  std::atomic<bool> draining_{true};
  std::thread drain_;
};

}  // namespace horizon::test
