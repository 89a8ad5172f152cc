// tests/support/usb_function.hpp — the device side of an emulated USB device, without umockdev.
//
// A UsbFunction is what sits behind the cable: it answers control transfers on endpoint 0 and
// fills bulk IN transfers. UsbdevfsNode (umockdev_usb.hpp) turns the usbdevfs ioctls a USB
// stack such as libusb sends to /dev/bus/usb/BBB/DDD into calls of this interface; device
// models (emulated_davis.hpp) implement it and stay testable without a testbed.
//
// Threads: the node calls a function from umockdev's worker thread; a function that the test
// also inspects must lock its state.
#pragma once

#include <cstddef>
#include <cstdint>
#include <span>
#include <string>
#include <vector>

namespace horizon::test {

/// The 8-byte set-up packet of a control transfer.
struct UsbSetup {
  std::uint8_t request_type = 0;  ///< bmRequestType (bit 7: IN)
  std::uint8_t request = 0;       ///< bRequest
  std::uint16_t value = 0;        ///< wValue
  std::uint16_t index = 0;        ///< wIndex
  std::uint16_t length = 0;       ///< wLength
  [[nodiscard]] bool in() const noexcept { return (request_type & 0x80U) != 0; }
};

/// How a transfer ends, as the host controller reports it (usbdevfs URB status).
enum class UsbStatus : std::uint8_t {
  kOk,        ///< completed (possibly short or empty)
  kPending,   ///< no answer yet: the URB stays queued (a timeout is the host's to declare)
  kStall,     ///< the endpoint answered STALL (-EPIPE)
  kOverflow,  ///< the device sent more than the buffer holds: babble (-EOVERFLOW)
  kError,     ///< a protocol / CRC error on the bus (-EPROTO)
};

struct UsbReply {
  UsbStatus status = UsbStatus::kOk;
  std::size_t length = 0;  ///< bytes written into the IN buffer (control: data stage only)
};

class UsbFunction {
 public:
  virtual ~UsbFunction() = default;
  /// A control transfer. OUT: `data` holds the data stage. IN: fill up to `data.size()`
  /// (= wLength) bytes and return how many.
  virtual UsbReply control(const UsbSetup& setup, std::span<std::uint8_t> data) = 0;
  /// A bulk IN transfer on `endpoint` asks for up to `buffer.size()` bytes; kPending keeps it
  /// queued (asked again at the next reap). Called in submission order.
  virtual UsbReply bulk_in(std::uint8_t endpoint, std::span<std::uint8_t> buffer) = 0;
  /// A bulk OUT transfer (default: accepted and dropped).
  virtual UsbReply bulk_out(std::uint8_t endpoint, std::span<const std::uint8_t> data) {
    (void)endpoint;
    return {UsbStatus::kOk, data.size()};
  }
  /// The host cleared the halt on `endpoint` (USBDEVFS_CLEAR_HALT).
  virtual void clear_halt(std::uint8_t endpoint) { (void)endpoint; }
};

/// What a USB device looks like in sysfs: the identity, strings and descriptors that
/// usb_device_record() turns into umockdev's record text.
struct UsbDeviceIdentity {
  std::uint16_t vid = 0;
  std::uint16_t pid = 0;
  std::uint16_t bcd_device = 0;
  std::string manufacturer;
  std::string product;
  std::string serial;
  int speed_mbps = 480;
  std::vector<std::uint8_t> descriptors;  ///< device descriptor + every configuration descriptor (wire order)
};

/// A device descriptor (18 bytes): USB 2.0, vendor class, ep0 packet 64, strings 1 / 2 / 3.
std::vector<std::uint8_t> usb_device_descriptor(std::uint16_t vid, std::uint16_t pid, std::uint16_t bcd_device);
/// One bulk endpoint descriptor (7 bytes).
std::vector<std::uint8_t> usb_bulk_endpoint(std::uint8_t address, std::uint16_t max_packet);
/// One interrupt endpoint descriptor (7 bytes).
std::vector<std::uint8_t> usb_interrupt_endpoint(std::uint8_t address, std::uint16_t max_packet, std::uint8_t interval);
/// Configuration 1 with one vendor-class interface 0 holding `endpoints` (concatenated endpoint descriptors).
std::vector<std::uint8_t> usb_config_descriptor(std::span<const std::uint8_t> endpoints, std::size_t endpoint_count);
/// A string descriptor (UTF-16LE of an ASCII string), or the language list for index 0.
std::vector<std::uint8_t> usb_string_descriptor(const std::string& ascii);

/// Answers the standard GET_DESCRIPTOR requests (device, configuration, strings 0..3) from
/// `id`; false when `setup` is not one of them.
bool usb_standard_request(const UsbDeviceIdentity& id, const UsbSetup& setup, std::span<std::uint8_t> data,
                          UsbReply& reply);

}  // namespace horizon::test
