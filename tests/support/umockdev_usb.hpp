// tests/support/umockdev_usb.hpp — a USB device under umockdev: its sysfs record and the usbdevfs ioctls.
//
// An unmodified USB stack (libusb's Linux backend) finds a device through sysfs / udev and
// talks to it through ioctls on /dev/bus/usb/BBB/DDD. UsbdevfsNode answers those ioctls for
// one UsbFunction (usb_function.hpp): capabilities, claim / release, clear halt, URBs
// submitted, reaped (USBDEVFS_REAPURB / REAPURBNDELAY) and discarded. UmockdevUsbDevice adds
// the device to a testbed from its identity (the record umockdev-record would print),
// removes it (the device left the bus: "remove" uevent, queued URBs reaped with ESHUTDOWN as
// the kernel does, then ENODEV) and plugs it back in ("add" uevent, fresh endpoint state).
//
// What usbdevfs does that this node imitates, and what it leaves out, is in docs/umockdev.md
// ("USB devices"). Threads: ioctls arrive on umockdev's worker thread; the counters and
// plug / unplug may be used from the test's thread (locked).
#pragma once

#include <cstddef>
#include <cstdint>
#include <deque>
#include <mutex>
#include <string>

#include "umockdev_testbed.hpp"
#include "usb_function.hpp"

namespace horizon::test {

class UsbdevfsNode : public IoctlHandler {
 public:
  explicit UsbdevfsNode(UsbFunction& function) : function_(function) {}
  bool ioctl(const IoctlCall& call) override;

  /// The device left the bus: URBs still queued are reaped with -ESHUTDOWN, then every call
  /// fails with ENODEV.
  void disconnect();
  /// A device plugged in again: no URBs, no claims, answering.
  void reconnect();

  struct Counters {
    std::uint64_t submitted = 0;
    std::uint64_t reaped = 0;
    std::uint64_t discarded = 0;
    std::uint64_t control = 0;
    std::uint64_t bulk_in = 0;
    std::uint64_t bulk_in_bytes = 0;
    std::uint64_t claims = 0;
    std::uint64_t releases = 0;
    std::uint64_t clear_halts = 0;
  };
  [[nodiscard]] Counters counters() const;
  /// URBs submitted and not reaped yet.
  [[nodiscard]] std::size_t queued() const;

 private:
  struct Urb {
    HeldIoctlMemory urb;     // struct usbdevfs_urb in the program's memory
    HeldIoctlMemory buffer;  // its data buffer
    std::uint64_t address = 0;
    std::uint8_t type = 0;
    std::uint8_t endpoint = 0;
    bool done = false;
    int status = 0;
    int actual = 0;
  };
  void submit(const IoctlCall& call);
  void reap(const IoctlCall& call);
  void discard(const IoctlCall& call);
  void answer_control(Urb& u);
  bool try_bulk(Urb& u);
  static void write_back(Urb& u);

  UsbFunction& function_;
  mutable std::mutex mutex_;
  std::deque<Urb> queue_;
  std::deque<Urb> cancelled_;
  std::deque<Urb> killed_;  ///< URBs of a connection that left before the host reaped them
  bool gone_ = false;
  Counters counters_;
};

/// The umockdev record of a USB device (P:/N:/E:/A:/H: lines) at bus `bus`, address `address`,
/// sysfs name `<bus>-<port>`.
std::string usb_device_record(const UsbDeviceIdentity& id, int bus, int address, int port);

/// One emulated USB device in a testbed: record + /dev/bus/usb node + handler.
class UmockdevUsbDevice {
 public:
  /// Attaches the handler to /dev/bus/usb/BBB/DDD (before anything opens it). Not plugged yet.
  UmockdevUsbDevice(UmockdevTestbed& testbed, UsbFunction& function, UsbDeviceIdentity id, int bus, int address,
                    int port = 1);
  ~UmockdevUsbDevice();
  UmockdevUsbDevice(const UmockdevUsbDevice&) = delete;
  UmockdevUsbDevice& operator=(const UmockdevUsbDevice&) = delete;

  /// Adds the device (sysfs, node, "add" uevent).
  void plug();
  /// The cable is pulled: the node stops answering (ESHUTDOWN / ENODEV), then the device is
  /// removed from the testbed ("remove" uevent).
  void unplug();
  [[nodiscard]] bool plugged() const noexcept { return plugged_; }
  [[nodiscard]] const std::string& devnode() const noexcept { return devnode_; }
  [[nodiscard]] const std::string& syspath() const noexcept { return syspath_; }
  [[nodiscard]] UsbdevfsNode& node() noexcept { return node_; }
  [[nodiscard]] const UsbDeviceIdentity& identity() const noexcept { return id_; }

 private:
  UmockdevTestbed& testbed_;
  UsbdevfsNode node_;
  UsbDeviceIdentity id_;
  int bus_;
  int address_;
  int port_;
  std::string devnode_;
  std::string syspath_;
  bool plugged_ = false;
};

}  // namespace horizon::test
