// tests/support/usb_function.cpp — descriptor builders and the standard requests of an emulated device.
#include "usb_function.hpp"

#include <algorithm>
#include <cstring>

namespace horizon::test {
namespace {
void put16(std::vector<std::uint8_t>& v, std::uint16_t x) {
  v.push_back(static_cast<std::uint8_t>(x & 0xFFU));
  v.push_back(static_cast<std::uint8_t>(x >> 8));
}
constexpr std::uint8_t kGetDescriptor = 6;
constexpr std::uint8_t kDescDevice = 1, kDescConfig = 2, kDescString = 3;
}  // namespace

std::vector<std::uint8_t> usb_device_descriptor(std::uint16_t vid, std::uint16_t pid, std::uint16_t bcd_device) {
  std::vector<std::uint8_t> d{18, kDescDevice};
  put16(d, 0x0200);                       // bcdUSB 2.00
  d.insert(d.end(), {0xFF, 0x00, 0x00});  // vendor class, subclass, protocol
  d.push_back(64);                        // bMaxPacketSize0
  put16(d, vid);
  put16(d, pid);
  put16(d, bcd_device);
  d.insert(d.end(), {1, 2, 3, 1});  // iManufacturer, iProduct, iSerialNumber, bNumConfigurations
  return d;
}

std::vector<std::uint8_t> usb_bulk_endpoint(std::uint8_t address, std::uint16_t max_packet) {
  std::vector<std::uint8_t> e{7, 5, address, 0x02};
  put16(e, max_packet);
  e.push_back(0);
  return e;
}

std::vector<std::uint8_t> usb_interrupt_endpoint(std::uint8_t address, std::uint16_t max_packet,
                                                 std::uint8_t interval) {
  std::vector<std::uint8_t> e{7, 5, address, 0x03};
  put16(e, max_packet);
  e.push_back(interval);
  return e;
}

std::vector<std::uint8_t> usb_config_descriptor(std::span<const std::uint8_t> endpoints, std::size_t endpoint_count) {
  const auto total = static_cast<std::uint16_t>(9 + 9 + endpoints.size());
  std::vector<std::uint8_t> c{9, kDescConfig};
  put16(c, total);
  c.insert(c.end(), {1, 1, 0, 0x80, 250});  // 1 interface, configuration 1, no string, bus powered, 500 mA
  c.insert(c.end(), {9, 4, 0, 0, static_cast<std::uint8_t>(endpoint_count), 0xFF, 0x00, 0x00, 0});
  c.insert(c.end(), endpoints.begin(), endpoints.end());
  return c;
}

std::vector<std::uint8_t> usb_string_descriptor(const std::string& ascii) {
  std::vector<std::uint8_t> s{static_cast<std::uint8_t>(2 + 2 * ascii.size()), kDescString};
  for (const char ch : ascii) put16(s, static_cast<std::uint8_t>(ch));
  return s;
}

bool usb_standard_request(const UsbDeviceIdentity& id, const UsbSetup& setup, std::span<std::uint8_t> data,
                          UsbReply& reply) {
  if (setup.request_type != 0x80 || setup.request != kGetDescriptor) return false;
  const auto type = static_cast<std::uint8_t>(setup.value >> 8);
  const auto index = static_cast<std::uint8_t>(setup.value & 0xFFU);
  std::vector<std::uint8_t> d;
  if (type == kDescDevice) {
    d.assign(id.descriptors.begin(), id.descriptors.begin() + std::min<std::size_t>(18, id.descriptors.size()));
  } else if (type == kDescConfig && id.descriptors.size() > 18) {
    d.assign(id.descriptors.begin() + 18, id.descriptors.end());
  } else if (type == kDescString) {
    if (index == 0) d = {4, kDescString, 0x09, 0x04};  // English (US)
    if (index == 1) d = usb_string_descriptor(id.manufacturer);
    if (index == 2) d = usb_string_descriptor(id.product);
    if (index == 3) d = usb_string_descriptor(id.serial);
  }
  if (d.empty()) {
    reply = {UsbStatus::kStall, 0};
    return true;
  }
  const std::size_t n = std::min(d.size(), data.size());
  std::memcpy(data.data(), d.data(), n);
  reply = {UsbStatus::kOk, n};
  return true;
}

}  // namespace horizon::test
