// tests/support/umockdev_usb.cpp — usbdevfs ioctls answered for a UsbFunction, and the device's record.
#include "umockdev_usb.hpp"

#include <fmt/format.h>
#include <sys/ioctl.h>
// sys/ioctl.h first: it defines the _IO* macros the usbdevfs request numbers use.
#include <linux/usbdevice_fs.h>
#include <umockdev.h>

#include <algorithm>
#include <cerrno>
#include <cstddef>
#include <cstring>

namespace horizon::test {
namespace {

constexpr std::size_t kSetupBytes = 8;
constexpr std::uint32_t kCapabilities = USBDEVFS_CAP_ZERO_PACKET | USBDEVFS_CAP_BULK_CONTINUATION |
                                        USBDEVFS_CAP_NO_PACKET_SIZE_LIM | USBDEVFS_CAP_REAP_AFTER_DISCONNECT;

int urb_status(UsbStatus s) {
  switch (s) {
    case UsbStatus::kOk: return 0;
    case UsbStatus::kPending: return -EINPROGRESS;
    case UsbStatus::kStall: return -EPIPE;
    case UsbStatus::kOverflow: return -EOVERFLOW;
    case UsbStatus::kError: return -EPROTO;
  }
  return -EPROTO;
}

UsbSetup parse_setup(std::span<const std::uint8_t> b) {
  UsbSetup s;
  if (b.size() < kSetupBytes) return s;
  s.request_type = b[0];
  s.request = b[1];
  s.value = static_cast<std::uint16_t>(b[2] | (b[3] << 8));
  s.index = static_cast<std::uint16_t>(b[4] | (b[5] << 8));
  s.length = static_cast<std::uint16_t>(b[6] | (b[7] << 8));
  return s;
}

std::string hex(std::span<const std::uint8_t> b) {
  std::string s;
  for (const std::uint8_t x : b) s += fmt::format("{:02x}", x);
  return s;
}

}  // namespace

// ---- UsbdevfsNode ---------------------------------------------------------------------

bool UsbdevfsNode::ioctl(const IoctlCall& call) {
  const unsigned long req = call.request();
  if (req == USBDEVFS_SUBMITURB) {
    submit(call);
    return true;
  }
  if (req == USBDEVFS_REAPURB || req == USBDEVFS_REAPURBNDELAY) {
    reap(call);
    return true;
  }
  if (req == USBDEVFS_DISCARDURB) {
    discard(call);
    return true;
  }
  std::unique_lock lock(mutex_);
  if (gone_) {
    call.complete(-1, ENODEV);
    return true;
  }
  switch (req) {
    case USBDEVFS_GET_CAPABILITIES: {
      const IoctlMemory caps = call.arg().resolve(0, sizeof(std::uint32_t));
      caps.put<std::uint32_t>(0, kCapabilities);
      call.complete(0);
      return true;
    }
    case USBDEVFS_CLAIMINTERFACE:
      ++counters_.claims;
      call.complete(0);
      return true;
    case USBDEVFS_RELEASEINTERFACE:
      ++counters_.releases;
      call.complete(0);
      return true;
    case USBDEVFS_CLEAR_HALT: {
      const auto ep = static_cast<std::uint8_t>(call.arg().resolve(0, sizeof(unsigned)).get<unsigned>(0));
      ++counters_.clear_halts;
      lock.unlock();
      function_.clear_halt(ep);
      call.complete(0);
      return true;
    }
    case USBDEVFS_SETCONFIGURATION:
    case USBDEVFS_SETINTERFACE:
    case USBDEVFS_RESET:
    case USBDEVFS_RESETEP: call.complete(0); return true;
    case USBDEVFS_GETDRIVER: call.complete(-1, ENODATA); return true;  // no kernel driver bound
    case USBDEVFS_IOCTL: call.complete(-1, ENODATA); return true;      // nothing to detach
    default: call.complete(-1, ENOTTY); return true;
  }
}

void UsbdevfsNode::submit(const IoctlCall& call) {
  const IoctlMemory urb = call.arg().resolve(0, sizeof(usbdevfs_urb));
  if (!urb.valid()) {
    call.complete(-1, EFAULT);
    return;
  }
  Urb u;
  u.address = urb.client_address();
  u.type = urb.get<std::uint8_t>(offsetof(usbdevfs_urb, type));
  u.endpoint = urb.get<std::uint8_t>(offsetof(usbdevfs_urb, endpoint));
  const int length = urb.get<int>(offsetof(usbdevfs_urb, buffer_length));
  if (length < 0 || (u.type == USBDEVFS_URB_TYPE_CONTROL && static_cast<std::size_t>(length) < kSetupBytes)) {
    call.complete(-1, EINVAL);
    return;
  }
  // Read the other fields before resolving the buffer pointer (resolve() rewrites it).
  const IoctlMemory buffer = urb.resolve(offsetof(usbdevfs_urb, buffer), static_cast<std::size_t>(length));
  u.urb = urb.hold();
  u.buffer = buffer.hold();
  std::unique_lock lock(mutex_);
  if (gone_) {
    call.complete(-1, ENODEV);
    return;
  }
  ++counters_.submitted;
  if (u.type == USBDEVFS_URB_TYPE_CONTROL) {
    ++counters_.control;
    lock.unlock();
    answer_control(u);  // the function may take its own lock
    lock.lock();
  }
  queue_.push_back(std::move(u));
  call.complete(0);
}

void UsbdevfsNode::answer_control(Urb& u) {
  const std::span<std::uint8_t> b = u.buffer.memory().bytes();
  const UsbSetup setup = parse_setup(b);
  const std::size_t room = std::min<std::size_t>(setup.length, b.size() - kSetupBytes);
  const UsbReply r = function_.control(setup, b.subspan(kSetupBytes, room));
  if (r.status == UsbStatus::kPending) return;  // never answered: the host's timeout cancels it
  u.done = true;
  u.status = urb_status(r.status);
  u.actual = static_cast<int>(setup.in() ? std::min(r.length, room) : room);
  if (r.status != UsbStatus::kOk && r.status != UsbStatus::kOverflow) u.actual = 0;
}

bool UsbdevfsNode::try_bulk(Urb& u) {
  const std::span<std::uint8_t> b = u.buffer.memory().bytes();
  UsbReply r;
  if ((u.endpoint & 0x80U) != 0) {
    r = function_.bulk_in(u.endpoint, b);
  } else {
    r = function_.bulk_out(u.endpoint, b);
  }
  if (r.status == UsbStatus::kPending) return false;
  u.done = true;
  u.status = urb_status(r.status);
  u.actual = static_cast<int>(std::min(r.length, b.size()));
  return true;
}

void UsbdevfsNode::write_back(Urb& u) {
  const IoctlMemory m = u.urb.memory();
  m.put<int>(offsetof(usbdevfs_urb, status), u.status);
  m.put<int>(offsetof(usbdevfs_urb, actual_length), u.actual);
}

void UsbdevfsNode::reap(const IoctlCall& call) {
  std::unique_lock lock(mutex_);
  Urb out;
  bool found = false;
  if (!cancelled_.empty()) {
    out = std::move(cancelled_.front());
    cancelled_.pop_front();
    out.status = -ENOENT;
    out.actual = 0;
    found = true;
  } else if (!killed_.empty()) {
    out = std::move(killed_.front());
    killed_.pop_front();
    out.status = -ESHUTDOWN;
    out.actual = 0;
    found = true;
  } else if (gone_) {
    if (queue_.empty()) {
      call.complete(-1, ENODEV);
      return;
    }
    out = std::move(queue_.front());  // the kernel kills every URB of a device that left
    queue_.pop_front();
    out.status = -ESHUTDOWN;
    out.actual = 0;
    found = true;
  } else {
    // Control URBs answered at submission come back first; bulk URBs complete in order per endpoint.
    std::uint32_t blocked = 0;  // endpoints whose oldest URB is still waiting
    for (auto it = queue_.begin(); it != queue_.end() && !found; ++it) {
      const std::uint32_t bit = 1U << (it->endpoint & 0x1FU);
      if (!it->done && it->type == USBDEVFS_URB_TYPE_BULK && (blocked & bit) == 0) {
        lock.unlock();
        const bool ready = try_bulk(*it);
        lock.lock();
        if (!ready) blocked |= bit;
        if (ready && (it->endpoint & 0x80U) != 0) {
          ++counters_.bulk_in;
          counters_.bulk_in_bytes += static_cast<std::uint64_t>(it->actual);
        }
      }
      if (it->done) {
        out = std::move(*it);
        queue_.erase(it);
        found = true;
        break;
      }
    }
  }
  if (!found) {
    call.complete(-1, EAGAIN);
    return;
  }
  ++counters_.reaped;
  lock.unlock();
  write_back(out);
  const IoctlMemory slot = call.arg().resolve(0, sizeof(void*));
  slot.set_pointer(0, out.urb.memory());
  call.complete(0);
}

void UsbdevfsNode::discard(const IoctlCall& call) {
  const auto address = call.arg().get<std::uint64_t>(0);  // the URB pointer itself
  std::unique_lock lock(mutex_);
  const auto it = std::find_if(queue_.begin(), queue_.end(), [&](const Urb& u) { return u.address == address; });
  if (it == queue_.end() || it->done) {
    call.complete(-1, gone_ ? ENODEV : EINVAL);  // already completed (or never submitted)
    return;
  }
  ++counters_.discarded;
  cancelled_.push_back(std::move(*it));
  queue_.erase(it);
  call.complete(0);
}

void UsbdevfsNode::disconnect() {
  const std::lock_guard lock(mutex_);
  gone_ = true;
}

void UsbdevfsNode::reconnect() {
  const std::lock_guard lock(mutex_);
  gone_ = false;
  // A replugged device is a new one: what the host submitted to the one that left is still
  // owed to it, and comes back killed (cancelled ones as cancelled), never lost.
  for (Urb& u : queue_) killed_.push_back(std::move(u));
  queue_.clear();
}

UsbdevfsNode::Counters UsbdevfsNode::counters() const {
  const std::lock_guard lock(mutex_);
  return counters_;
}

std::size_t UsbdevfsNode::queued() const {
  const std::lock_guard lock(mutex_);
  return queue_.size() + cancelled_.size() + killed_.size();
}

// ---- the record ------------------------------------------------------------------------

std::string usb_device_record(const UsbDeviceIdentity& id, int bus, int address, int port) {
  const std::string node = fmt::format("bus/usb/{:03d}/{:03d}", bus, address);
  std::string r;
  r += fmt::format("P: /devices/pci0000:00/0000:00:14.0/usb{}/{}-{}\n", bus, bus, port);
  r += fmt::format("N: {}\n", node);
  r += fmt::format("E: DEVNAME=/dev/{}\n", node);
  r += "E: DEVTYPE=usb_device\nE: DRIVER=usb\nE: SUBSYSTEM=usb\n";
  r += fmt::format("E: PRODUCT={:x}/{:x}/{:x}\n", id.vid, id.pid, id.bcd_device);
  r += fmt::format("E: BUSNUM={:03d}\nE: DEVNUM={:03d}\n", bus, address);
  r += fmt::format("E: MAJOR=189\nE: MINOR={}\n", (bus - 1) * 128 + address - 1);
  const auto attr = [&r](const char* k, const std::string& v) { r += fmt::format("A: {}={}\\n\n", k, v); };
  attr("busnum", std::to_string(bus));
  attr("devnum", std::to_string(address));
  attr("idVendor", fmt::format("{:04x}", id.vid));
  attr("idProduct", fmt::format("{:04x}", id.pid));
  attr("bcdDevice", fmt::format("{:04x}", id.bcd_device));
  attr("speed", std::to_string(id.speed_mbps));
  attr("bConfigurationValue", "1");
  attr("bNumConfigurations", "1");
  attr("manufacturer", id.manufacturer);
  attr("product", id.product);
  attr("serial", id.serial);
  attr("dev", fmt::format("189:{}", (bus - 1) * 128 + address - 1));
  r += fmt::format("H: descriptors={}\n", hex(id.descriptors));
  return r;
}

// ---- UmockdevUsbDevice -----------------------------------------------------------------

UmockdevUsbDevice::UmockdevUsbDevice(UmockdevTestbed& testbed, UsbFunction& function, UsbDeviceIdentity id, int bus,
                                     int address, int port)
    : testbed_(testbed),
      node_(function),
      id_(std::move(id)),
      bus_(bus),
      address_(address),
      port_(port),
      devnode_(fmt::format("/dev/bus/usb/{:03d}/{:03d}", bus, address)),
      syspath_(fmt::format("/sys/devices/pci0000:00/0000:00:14.0/usb{}/{}-{}", bus, bus, port)) {
  testbed_.attach(devnode_, node_);
}

UmockdevUsbDevice::~UmockdevUsbDevice() {
  if (plugged_) {
    node_.disconnect();
    testbed_.remove_device(syspath_);
  }
  testbed_.detach(devnode_);
}

void UmockdevUsbDevice::plug() {
  if (plugged_) return;
  node_.reconnect();
  testbed_.add_from_record(usb_device_record(id_, bus_, address_, port_));
  // libumockdev announces a device itself only to a process under the preload.
  if (umockdev_in_mock_environment() == FALSE) testbed_.uevent(syspath_, "add");
  plugged_ = true;
}

void UmockdevUsbDevice::unplug() {
  if (!plugged_) return;
  node_.disconnect();
  testbed_.remove_device(syspath_);
  plugged_ = false;
}

}  // namespace horizon::test
