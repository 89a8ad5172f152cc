// horizon/runtime/usb_context.hpp — libusb joined to the reactor through its pollfd API.
//
// The pollfd notifiers are registered before the initial descriptors are read
// (so none is missed); each descriptor is wrapped in an asio stream_descriptor
// waiting for read (and for write where libusb asks POLLOUT); on every wake
// libusb_handle_events_timeout_completed runs with a zero timeout. Descriptors
// libusb removes are released (never closed: libusb owns them). When libusb
// cannot report timeouts through a descriptor, an asio timer follows
// libusb_get_next_timeout. No libusb thread of ours, no polling sleeps — except for a
// descriptor epoll cannot watch (a regular file: poll(2) calls it always ready). That never
// happens with a real usbfs node; under umockdev the emulated /dev/bus/usb node is such a
// file, and while one is registered libusb's events are handled every kUnwatchablePeriod.
// Reactor thread only.
#pragma once

#include <libusb.h>

#include <boost/asio/io_context.hpp>
#include <boost/asio/posix/stream_descriptor.hpp>
#include <boost/asio/steady_timer.hpp>
#include <chrono>
#include <cstdint>
#include <map>
#include <memory>
#include <string>

#include "horizon/protocol/davis_registers.hpp"

namespace horizon::runtime {

/// DAVIS USB identification (protocol/davis_registers.hpp, docs/davis-protocol.md).
inline constexpr std::uint16_t kDavisVid = protocol::davis::kVid;
inline constexpr std::uint16_t kDavisPidFx2 = protocol::davis::kPidFx2;
inline constexpr std::uint16_t kDavisPidFx3 = protocol::davis::kPidFx3;

/// The message the daemon prints while no camera is attached.
std::string missing_camera_message(bool hotplug);

class UsbContext {
 public:
  /// libusb_init + pollfd registration; throws std::runtime_error naming libusb's error.
  explicit UsbContext(boost::asio::io_context& io);
  ~UsbContext();
  UsbContext(const UsbContext&) = delete;
  UsbContext& operator=(const UsbContext&) = delete;

  [[nodiscard]] libusb_context* get() const noexcept { return ctx_; }
  [[nodiscard]] std::size_t watched_fds() const noexcept { return watches_.size(); }
  [[nodiscard]] std::uint64_t event_calls() const noexcept { return event_calls_; }
  [[nodiscard]] bool timeouts_via_fd() const noexcept { return timeouts_via_fd_; }
  /// Registered descriptors epoll cannot watch (serviced by the period timer).
  [[nodiscard]] std::size_t unwatchable_fds() const noexcept;
  /// How often libusb's events are handled while an unwatchable descriptor is registered.
  static constexpr std::chrono::microseconds kUnwatchablePeriod{200};
  [[nodiscard]] static bool hotplug_supported() noexcept;
  /// Handles pending libusb events now (zero timeout).
  void handle_events() noexcept;
  /// Number of DAVIS devices (VID 0x152A, PID 0x841B/0x841A) currently enumerated.
  [[nodiscard]] std::size_t count_davis() const;

 private:
  struct Watch {
    explicit Watch(boost::asio::io_context& io, int fd) : sd(io, fd) {}
    boost::asio::posix::stream_descriptor sd;
    bool active = true;
    bool want_write = false;
    bool unwatchable = false;  // epoll refused it (a regular file): always ready
  };
  static void LIBUSB_CALL on_added(int fd, short events, void* self);
  static void LIBUSB_CALL on_removed(int fd, void* self);
  void add(int fd, short events);
  void remove(int fd);
  void wait_read(const std::shared_ptr<Watch>& w);
  void wait_write(const std::shared_ptr<Watch>& w);
  void update_timer();
  void watch_unwatchable(const std::shared_ptr<Watch>& w);
  void arm_period();

  boost::asio::io_context& io_;
  libusb_context* ctx_ = nullptr;
  std::map<int, std::shared_ptr<Watch>> watches_;
  boost::asio::steady_timer timer_;
  boost::asio::steady_timer period_;
  bool period_armed_ = false;
  bool timeouts_via_fd_ = false;
  std::uint64_t event_calls_ = 0;
};

}  // namespace horizon::runtime
