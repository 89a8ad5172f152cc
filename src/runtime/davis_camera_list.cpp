// src/runtime/davis_camera_list.cpp — `horizon devices`: every DAVIS on the bus, opened, probed, released.
//
// Synchronous libusb on a private context: find VID 0x152A / PID 0x841B, 0x841A, 0x8419, open (a
// permission failure names the udev rule), read the serial, claim interface 0 (busy = another
// program has it), read the probe registers with 0xC0/0xBF requests, check them as the driver
// does (davis_check_device()), release and close.
#include <fmt/format.h>
#include <libusb.h>

#include <array>
#include <memory>
#include <stdexcept>

#include "horizon/protocol/davis_registers.hpp"
#include "horizon/protocol/dvxplorer.hpp"
#include "horizon/runtime/davis_port.hpp"

namespace horizon::runtime {
namespace {
namespace pd = protocol::davis;
constexpr unsigned kTimeoutMs = 1000;

std::string serial_of(libusb_device_handle* h, const libusb_device_descriptor& d) {
  std::array<unsigned char, 64> sn{};
  if (d.iSerialNumber == 0) return {};
  const int len = libusb_get_string_descriptor_ascii(h, d.iSerialNumber, sn.data(), sn.size() - 1);
  return len > 0 ? std::string(reinterpret_cast<const char*>(sn.data()), static_cast<std::size_t>(len)) : std::string();
}

// Reads the probe registers (the device family's, davis_probe_requests()); "" on success, else what failed.
std::string probe(libusb_device_handle* h, DavisDeviceInfo& info) {
  std::vector<std::uint32_t> values;
  for (const davis::ControlRequest& rq : davis_probe_requests(info.pid)) {
    std::array<unsigned char, pd::kValueBytes> v{};
    const int n = libusb_control_transfer(h, rq.request_type, rq.request, rq.value, rq.index, v.data(),
                                          static_cast<std::uint16_t>(v.size()), kTimeoutMs);
    if (n != static_cast<int>(v.size()))
      return fmt::format("reading register ({}, {}) failed ({})", rq.value, rq.index,
                         n < 0 ? libusb_error_name(n) : "short answer");
    values.push_back(pd::be32(v.data()));
  }
  davis_apply_probe(info, values);
  return {};
}

DavisListing list_one(libusb_device* dev, const libusb_device_descriptor& d) {
  DavisListing l;
  l.info.pid = d.idProduct;
  l.info.firmware_version = d.bcdDevice & 0xFFU;
  l.info.bus = libusb_get_bus_number(dev);
  l.info.address = libusb_get_device_address(dev);
  l.model = d.idProduct == protocol::dvxplorer::kPid ? std::string("DVXplorer")
                                                     : fmt::format("DAVIS ({})", davis_usb_chip(d.idProduct));
  libusb_device_handle* h = nullptr;
  if (const int e = libusb_open(dev, &h); e != 0) {
    l.why = fmt::format("cannot open ({}){}", libusb_error_name(e),
                        e == LIBUSB_ERROR_ACCESS
                            ? " — install the udev rule: sudo cp tools/99-horizon.rules /etc/udev/rules.d/ && sudo "
                              "udevadm control --reload && sudo udevadm trigger (then replug), or run as root"
                            : "");
    return l;
  }
  l.info.serial = serial_of(h, d);
  if (const int e = libusb_claim_interface(h, pd::kInterface); e != 0) {
    l.why = fmt::format("cannot claim interface {} ({}){}", pd::kInterface, libusb_error_name(e),
                        e == LIBUSB_ERROR_BUSY ? " — another program (DV, jAER, a running horizon) has it" : "");
    libusb_close(h);
    return l;
  }
  l.why = probe(h, l.info);
  l.probed = l.why.empty();
  if (l.probed) {
    l.model = davis_is_dvxplorer(l.info) ? davis_model_name(l.info) : davis_chip_name(l.info.chip_id);
    l.why = davis_check_device(l.info);
    l.usable = l.why.empty();
  }
  libusb_release_interface(h, pd::kInterface);
  libusb_close(h);
  return l;
}
}  // namespace

std::string davis_chip_name(std::uint32_t chip_id) {
  static constexpr std::array<const char*, 10> kNames{"DAVIS240A", "DAVIS240B", "DAVIS240C", "DAVIS128", "DAVIS346A",
                                                      "DAVIS346B", "DAVIS640",  "DAVIS640H", "DAVIS208", "DAVIS346C"};
  return chip_id < kNames.size() ? kNames[chip_id] : fmt::format("chip {}", chip_id);
}

std::vector<DavisListing> list_davis_devices() {
  libusb_context* ctx = nullptr;
  if (const int e = libusb_init(&ctx); e != 0)
    throw std::runtime_error(fmt::format("libusb_init failed: {}", libusb_error_name(e)));
  const std::unique_ptr<libusb_context, void (*)(libusb_context*)> guard(ctx, libusb_exit);
  libusb_device** list = nullptr;
  const ssize_t n = libusb_get_device_list(ctx, &list);
  std::vector<DavisListing> out;
  for (ssize_t i = 0; i < n; ++i) {
    libusb_device_descriptor d{};
    if (libusb_get_device_descriptor(list[i], &d) != 0 || d.idVendor != pd::kVid || !davis_usb_pid(d.idProduct))
      continue;
    out.push_back(list_one(list[i], d));
  }
  if (list != nullptr) libusb_free_device_list(list, 1);
  return out;
}

}  // namespace horizon::runtime
