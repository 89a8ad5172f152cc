// horizon/runtime/usb_context.hpp — libusb joined to the reactor through its pollfd API.
//
// The pollfd notifiers are registered before the initial descriptors are read
// (so none is missed); each descriptor is wrapped in an asio stream_descriptor
// waiting for read (and for write where libusb asks POLLOUT); on every wake
// libusb_handle_events_timeout_completed runs with a zero timeout. Descriptors
// libusb removes are released (never closed: libusb owns them). When libusb
// cannot report timeouts through a descriptor, an asio timer follows
// libusb_get_next_timeout. No libusb thread of ours.
//
// libusb's descriptors are level-triggered (a device node stays "ready" while a completed
// transfer waits to be reaped); asio's epoll reactor is edge-triggered and drops an edge that
// arrives while no wait is queued (between a wake and the next wait). A completion whose edge
// is dropped that way waits for the next completion — and the last ones of a drain (every
// transfer cancelled after an unplug) have none, so the driver never learnt they were back.
// Hence the backstop: while a device descriptor is registered (a device is open), libusb's
// events are also handled every kBackstopPeriod, whatever the descriptors say; every
// kUnwatchablePeriod instead while a descriptor epoll cannot watch at all is registered (a
// regular file, which poll(2) calls always ready; a real usbfs node never is). docs/davis-driver.md,
// "The USB event loop". Reactor thread only.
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
  /// How often libusb's events are handled anyway while a device descriptor is registered
  /// (the bound on a completion whose readiness edge the reactor dropped).
  static constexpr std::chrono::microseconds kBackstopPeriod{1000};
  /// Registered descriptors that are a device's (libusb's own event and timer descriptors excluded).
  [[nodiscard]] std::size_t device_fds() const noexcept;
  /// Event handlings the backstop period ran (not woken by a descriptor or libusb's timer).
  [[nodiscard]] std::uint64_t backstop_calls() const noexcept { return backstop_calls_; }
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
    bool device = false;       // not one of libusb's own descriptors (present at init)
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
  [[nodiscard]] std::chrono::microseconds period() const noexcept;

  boost::asio::io_context& io_;
  libusb_context* ctx_ = nullptr;
  std::map<int, std::shared_ptr<Watch>> watches_;
  boost::asio::steady_timer timer_;
  boost::asio::steady_timer period_;
  bool period_armed_ = false;
  bool timeouts_via_fd_ = false;
  bool initialised_ = false;  // the initial descriptors are registered: later ones are devices'
  std::uint64_t event_calls_ = 0;
  std::uint64_t backstop_calls_ = 0;
};

}  // namespace horizon::runtime
