// horizon/runtime/davis_port.hpp — the DAVIS driver's hardware seam: what DavisCamera needs from USB.
//
// DavisCamera (the lifecycle) talks to the camera only through a DavisPort: find + open +
// claim, asynchronous control transfers, N bulk transfers on 0x82 resubmitted from their
// completions, cancel, close, a synchronous stop path and hotplug arrivals. Results are
// DavisTransferStatus values, never a USB stack's own codes: make_libusb_davis_port()
// (davis_camera_usb.cpp) is the only code that knows libusb; tests drive a fake port, and an
// emulated device can stand behind the libusb one. All calls and callbacks on the reactor
// thread; callbacks may run inside the USB stack's event handling.
#pragma once

#include <boost/asio/io_context.hpp>
#include <cstddef>
#include <cstdint>
#include <functional>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "horizon/runtime/davis_protocol.hpp"

namespace horizon::runtime {

class DavisPort {
 public:
  struct OpenResult {
    enum class Kind : std::uint8_t { kOpened, kNotFound, kFailed };
    Kind kind = Kind::kNotFound;
    std::string message;   ///< kFailed: why (names VID:PID, bus/address, the USB error, a udev hint)
    DavisDeviceInfo info;  ///< kOpened: pid, serial, firmware, bus, address
  };
  /// kCompleted = success; `in` holds the IN data.
  using ControlHandler = std::function<void(DavisTransferStatus status, std::span<const std::uint8_t> in)>;
  using TransferHandler = std::function<void(std::size_t slot, DavisTransferStatus, std::span<const std::byte> bytes,
                                             std::int64_t arrival_ns)>;

  virtual ~DavisPort() = default;
  /// Finds, opens and claims (interface 0) the first DAVIS whose serial matches ("" = any).
  virtual OpenResult open(const std::string& serial) = 0;
  /// Asynchronous control transfer; `done` runs exactly once (also after cancel/close), never
  /// from inside control() itself.
  virtual void control(const davis::ControlRequest& request, ControlHandler done) = 0;
  /// Clears the halt on 0x82, allocates and submits `count` bulk transfers of `bytes`. "" = ok.
  virtual std::string start_transfers(std::size_t count, std::size_t bytes, TransferHandler handler) = 0;
  /// Resubmits one transfer from its completion; false when that failed (device gone).
  virtual bool resubmit(std::size_t slot) = 0;
  /// Requests cancellation of every bulk and control transfer in flight (completions follow).
  virtual void cancel_all() = 0;
  /// Transfers (bulk + control) whose completion has not run yet.
  [[nodiscard]] virtual std::size_t in_flight() const = 0;
  /// Releases interface and handle and frees the transfers. Precondition: in_flight() == 0.
  virtual void close() = 0;
  /// Stop path: best-effort synchronous `request` (all off), cancel, wait (bounded) for the
  /// completions, close. Safe when nothing is open.
  virtual void shutdown(const davis::ControlRequest& request) = 0;
  /// Calls `on_arrival` (posted to the reactor) when a DAVIS is plugged in; false when hotplug is unavailable.
  virtual bool watch_arrivals(std::function<void()> on_arrival) = 0;
};

/// The libusb port (owns a UsbContext joined to `io`). Throws std::runtime_error if libusb_init fails.
std::unique_ptr<DavisPort> make_libusb_davis_port(boost::asio::io_context& io);

/// One camera on the bus as `horizon devices` lists it.
struct DavisListing {
  DavisDeviceInfo info;  ///< pid, serial, firmware, bus, address; the probe values when it could be read
  std::string model;     ///< "DAVIS240C", "DAVIS346B", ... from the chip id ("DAVIS (FX2)" before the probe)
  bool probed = false;   ///< the SYSINFO / DVS registers were read
  bool usable = false;   ///< horizon can open and drive it as it is
  std::string why;       ///< why not (permissions + the udev rule, busy, versions, unsupported chip)
};
/// Every iniVation DAVIS on the USB buses (VID 0x152A, PID 0x841B / 0x841A): opened, claimed and
/// probed one by one with synchronous requests, then released. Not for the reactor thread of a
/// running daemon (it blocks for up to 1 s per request). Throws std::runtime_error if libusb_init fails.
std::vector<DavisListing> list_davis_devices();
/// The chip's name for a SYSINFO CHIP_IDENTIFIER ("chip N" when unknown).
std::string davis_chip_name(std::uint32_t chip_id);

}  // namespace horizon::runtime
