// src/runtime/usb_context.cpp — libusb pollfd integration with asio.
#include "horizon/runtime/usb_context.hpp"

#include <fmt/format.h>
#include <poll.h>

#include <stdexcept>

namespace horizon::runtime {

std::string missing_camera_message(bool hotplug) {
  return fmt::format("no DAVIS camera found (USB VID 0x{:04X}, PID 0x{:04X} FX2 / 0x{:04X} FX3); {}", kDavisVid,
                     kDavisPidFx2, kDavisPidFx3,
                     hotplug ? "waiting for it to be plugged in (hotplug)" : "rescanning every second");
}

UsbContext::UsbContext(boost::asio::io_context& io) : io_(io), timer_(io), period_(io) {
  if (const int e = libusb_init(&ctx_); e != 0)
    throw std::runtime_error(fmt::format("libusb_init failed: {}", libusb_error_name(e)));
  // Notifiers first, then the initial set: a descriptor added in between is not lost.
  libusb_set_pollfd_notifiers(ctx_, &UsbContext::on_added, &UsbContext::on_removed, this);
  if (const libusb_pollfd** fds = libusb_get_pollfds(ctx_)) {
    for (const libusb_pollfd** p = fds; *p != nullptr; ++p) add((*p)->fd, (*p)->events);
    libusb_free_pollfds(fds);
  }
  timeouts_via_fd_ = libusb_pollfds_handle_timeouts(ctx_) != 0;
  initialised_ = true;
  update_timer();
}

UsbContext::~UsbContext() {
  libusb_set_pollfd_notifiers(ctx_, nullptr, nullptr, nullptr);
  for (auto& [fd, w] : watches_) {
    w->active = false;
    (void)w->sd.release();  // libusb owns and closes its descriptors
  }
  watches_.clear();
  timer_.cancel();
  period_.cancel();
  libusb_exit(ctx_);
}

bool UsbContext::hotplug_supported() noexcept { return libusb_has_capability(LIBUSB_CAP_HAS_HOTPLUG) != 0; }

void LIBUSB_CALL UsbContext::on_added(int fd, short events, void* self) {
  static_cast<UsbContext*>(self)->add(fd, events);
}
void LIBUSB_CALL UsbContext::on_removed(int fd, void* self) { static_cast<UsbContext*>(self)->remove(fd); }

void UsbContext::add(int fd, short events) {
  remove(fd);
  auto w = std::make_shared<Watch>(io_, fd);
  w->want_write = (events & POLLOUT) != 0;
  w->device = initialised_;
  watches_[fd] = w;
  if ((events & POLLIN) != 0) wait_read(w);
  if (w->want_write) wait_write(w);
  if (w->device) arm_period();
}

void UsbContext::remove(int fd) {
  auto it = watches_.find(fd);
  if (it == watches_.end()) return;
  it->second->active = false;
  (void)it->second->sd.release();  // cancels our waits; the descriptor stays open for libusb
  watches_.erase(it);
}

void UsbContext::wait_read(const std::shared_ptr<Watch>& w) {
  w->sd.async_wait(boost::asio::posix::stream_descriptor::wait_read, [this, w](const boost::system::error_code& ec) {
    if (!w->active) return;
    if (ec == boost::asio::error::operation_not_supported) return watch_unwatchable(w);
    if (ec) return;
    handle_events();
    if (w->active) wait_read(w);
  });
}

void UsbContext::wait_write(const std::shared_ptr<Watch>& w) {
  w->sd.async_wait(boost::asio::posix::stream_descriptor::wait_write, [this, w](const boost::system::error_code& ec) {
    if (!w->active) return;
    if (ec == boost::asio::error::operation_not_supported) return watch_unwatchable(w);
    if (ec) return;
    handle_events();
    if (w->active && w->want_write) wait_write(w);
  });
}

// epoll refused the descriptor (asio reports operation_not_supported): it is a regular file,
// which poll(2) reports always ready, so libusb's events are handled on the short period.
void UsbContext::watch_unwatchable(const std::shared_ptr<Watch>& w) {
  w->unwatchable = true;
  arm_period();
}

std::size_t UsbContext::unwatchable_fds() const noexcept {
  std::size_t n = 0;
  for (const auto& [fd, w] : watches_) n += w->unwatchable ? 1 : 0;
  return n;
}

std::size_t UsbContext::device_fds() const noexcept {
  std::size_t n = 0;
  for (const auto& [fd, w] : watches_) n += w->device ? 1 : 0;
  return n;
}

// kUnwatchablePeriod while an unwatchable descriptor is registered, kBackstopPeriod while a
// device's is, 0 (no period) otherwise.
std::chrono::microseconds UsbContext::period() const noexcept {
  if (unwatchable_fds() != 0) return kUnwatchablePeriod;
  if (device_fds() != 0) return kBackstopPeriod;
  return std::chrono::microseconds{0};
}

void UsbContext::arm_period() {
  if (period_armed_) return;
  const std::chrono::microseconds p = period();
  if (p.count() == 0) return;
  period_armed_ = true;
  period_.expires_after(p);
  period_.async_wait([this](const boost::system::error_code& ec) {
    period_armed_ = false;
    if (ec || period().count() == 0) return;
    ++backstop_calls_;
    handle_events();
    arm_period();
  });
}

void UsbContext::handle_events() noexcept {
  timeval zero{0, 0};
  ++event_calls_;
  libusb_handle_events_timeout_completed(ctx_, &zero, nullptr);
  update_timer();
}

void UsbContext::update_timer() {
  if (timeouts_via_fd_) return;
  timeval tv{};
  if (libusb_get_next_timeout(ctx_, &tv) != 1) return;
  timer_.expires_after(std::chrono::seconds(tv.tv_sec) + std::chrono::microseconds(tv.tv_usec));
  timer_.async_wait([this](const boost::system::error_code& ec) {
    if (!ec) handle_events();
  });
}

std::size_t UsbContext::count_davis() const {
  libusb_device** list = nullptr;
  const ssize_t n = libusb_get_device_list(ctx_, &list);
  std::size_t found = 0;
  for (ssize_t i = 0; i < n; ++i) {
    libusb_device_descriptor d{};
    if (libusb_get_device_descriptor(list[i], &d) == 0 && d.idVendor == kDavisVid &&
        (d.idProduct == kDavisPidFx2 || d.idProduct == kDavisPidFx3))
      ++found;
  }
  if (list != nullptr) libusb_free_device_list(list, 1);
  return found;
}

}  // namespace horizon::runtime
