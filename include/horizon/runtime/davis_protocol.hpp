// horizon/runtime/davis_protocol.hpp — the DAVIS driver's pure half: requests, probe, start sequence, states.
//
// Everything of the DAVIS240C driver that needs no device, no clock and no reactor, built on
// the protocol layer's register tables (protocol/davis_registers.hpp, protocol/davis240c.hpp):
// the vendor control requests as USB set-up packets (0xBF one register, 0xC2 several), the
// device information read at open and the checks it must pass, the configuration and start
// sequence as a list of steps, the capture-header pairs, the completion status of a transfer,
// and the driver's state table. The facts: docs/davis-protocol.md; the driver that runs them:
// docs/davis-driver.md. Pure; allocates (strings, vectors), so start-up only, except the
// state table and to_string().
#pragma once

#include <cstdint>
#include <span>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "horizon/protocol/davis240c.hpp"
#include "horizon/protocol/davis346.hpp"
#include "horizon/protocol/davis_registers.hpp"
#include "horizon/protocol/davis_wire.hpp"
#include "horizon/protocol/dvxplorer.hpp"
#include "horizon/runtime/config.hpp"

namespace horizon::runtime {
namespace davis {

using protocol::davis::ParamAddress;
using protocol::davis::ParamWrite;

/// One control transfer on endpoint 0: the set-up packet and the data stage.
struct ControlRequest {
  std::uint8_t request_type = 0;   ///< bmRequestType
  std::uint8_t request = 0;        ///< bRequest
  std::uint16_t value = 0;         ///< wValue
  std::uint16_t index = 0;         ///< wIndex
  std::vector<std::uint8_t> data;  ///< OUT payload, or zeros of the IN length
};

/// 0x40/0xBF, wValue = module, wIndex = param, 4 bytes big-endian.
ControlRequest config_write(std::uint8_t module, std::uint8_t param, std::uint32_t value);
/// 0xC0/0xBF, 4 bytes to read (decode with protocol::davis::be32()).
ControlRequest config_read(std::uint8_t module, std::uint8_t param);
/// 0x40/0xBF to module 5 of a DVXplorer: wIndex = the 16-bit sensor register, 4 bytes BE (the byte last).
ControlRequest sensor_write(std::uint16_t reg, std::uint8_t value);
/// 0xC0/0xBF from module 5 of a DVXplorer: the sensor register's byte, as a 4-byte BE value.
ControlRequest sensor_read(std::uint16_t reg);
/// 0x40/0xC2, wValue = N, N × {module, param, value BE}. Throws std::invalid_argument when N = 0
/// or N > 85 (one 512-byte request).
ControlRequest config_write_multiple(std::span<const ParamWrite> writes);

/// The tables of a supported chip (DAVIS240C, DAVIS346A / B / C), or nullptr.
[[nodiscard]] const protocol::davis::DavisModel* model_for_chip(std::uint32_t chip_id) noexcept;

/// Empty when the device is usable; else why not (logic 18, patch ≥ 1, firmware ≥ 4 on an FX2 /
/// ≥ 6 on an FX3, a supported chip id).
std::string check_versions(std::uint16_t pid, std::uint32_t logic_version, std::uint32_t logic_patch,
                           std::uint32_t firmware_version, std::uint32_t chip_id);

}  // namespace davis

/// What the camera told us at open (USB descriptors + SYSINFO/DVS reads).
struct DavisDeviceInfo {
  std::uint16_t pid = 0;
  std::string serial;
  std::uint32_t firmware_version = 0;  ///< low byte of bcdDevice
  std::uint8_t bus = 0;
  std::uint8_t address = 0;
  std::uint32_t logic_version = 0;
  std::uint32_t logic_patch = 0;
  std::uint32_t chip_id = 0;
  std::uint32_t device_is_master = 0;
  std::uint32_t logic_clock_mhz = 0;
  std::uint32_t adc_clock_mhz = 0;
  std::uint32_t usb_clock_mhz = 0;
  std::uint32_t clock_deviation_x1000 = 1000;
  std::uint16_t width = 240;   ///< DVS columns (after the invertXY swap)
  std::uint16_t height = 180;  ///< DVS rows
  bool invert_xy = false;
  bool mux_has_statistics = false;
  bool dvs_has_statistics = false;
  bool dvs_has_ba_filter = false;
  std::uint32_t digital_enable = 0;   ///< DVXplorer: sensor DIGITAL_ENABLE as read at open
  std::uint32_t subsample_ratio = 0;  ///< DVXplorer: sensor SUBSAMPLE_RATIO as read at open
};

/// A product id this driver opens: DAVIS FX2 0x841B, DAVIS FX3 0x841A, DVXplorer 0x8419.
[[nodiscard]] constexpr bool davis_usb_pid(std::uint16_t pid) noexcept {
  return pid == protocol::davis::kPidFx2 || pid == protocol::davis::kPidFx3 || pid == protocol::dvxplorer::kPid;
}
/// True for a DVXplorer (PID 0x8419): its own probe, checks, start sequence and event format.
[[nodiscard]] constexpr bool davis_is_dvxplorer(const DavisDeviceInfo& info) noexcept {
  return info.pid == protocol::dvxplorer::kPid;
}
/// The event format of the device's stream.
[[nodiscard]] constexpr protocol::WireFormat davis_wire_format(const DavisDeviceInfo& info) noexcept {
  return davis_is_dvxplorer(info) ? protocol::WireFormat::kDvxplorer : protocol::WireFormat::kDavis;
}
/// The model's name from the probed chip id: "DAVIS240C", "DAVIS346B", "DVXplorer", "DVXplorer Lite"...
[[nodiscard]] std::string davis_model_name(const DavisDeviceInfo& info);
/// "FX2", "FX3" (the DVXplorer has an FX3) for the device's product id.
[[nodiscard]] const char* davis_usb_chip(std::uint16_t pid) noexcept;

/// The registers read at open, in order (protocol::davis::kProbeParams); davis_apply_probe() takes their values.
[[nodiscard]] std::span<const davis::ParamAddress> davis_probe_params() noexcept;
/// The probe reads for a device with product id `pid`, in order: davis_probe_params() on a DAVIS;
/// protocol::dvxplorer::kProbeParams and then kProbeSensorRegs on a DVXplorer.
[[nodiscard]] std::vector<davis::ControlRequest> davis_probe_requests(std::uint16_t pid);
/// Fills the SYSINFO/DVS fields of `info` from the probe values (the order of
/// davis_probe_requests(info.pid)). Does nothing when the count does not match.
void davis_apply_probe(DavisDeviceInfo& info, std::span<const std::uint32_t> values) noexcept;
/// Empty when the device is usable (a supported chip); else why not (versions, chip, size, clock).
std::string davis_check_device(const DavisDeviceInfo& info);

/// One step of the start-up sequence.
struct DavisStep {
  enum class Kind : std::uint8_t { kControl, kDelay, kStartTransfers };
  Kind kind = Kind::kControl;
  davis::ControlRequest request;  ///< kControl: OUT request to send
  int delay_ms = 0;               ///< kDelay
  std::string what;               ///< for logs and errors
};

/// The chip's tables for `info` (the DAVIS240C's when the chip is not supported).
[[nodiscard]] const protocol::davis::DavisModel& davis_model(const DavisDeviceInfo& info) noexcept;
/// The configuration + start sequence for `section` on `info`, with the biases and chip
/// configuration of its chip (docs/davis-protocol.md,
/// "Configuration and start sequence"): biases and chip config, FPGA defaults, early-packet
/// delay, all off, 10 ms, clear halt + submit transfers, RUN_CHIP, 200 ms, USB/TIMESTAMP/MUX
/// RUN, 50 ms, DVS RUN (+ APS / IMU when asked). Pure.
std::vector<DavisStep> davis_start_steps(const DavisSection& section, const DavisDeviceInfo& info);
/// The "all off" request sent before the transfers are cancelled at stop (a DAVIS's; the
/// DVXplorer's with davis_stop_request(pid)).
davis::ControlRequest davis_stop_request();
davis::ControlRequest davis_stop_request(std::uint16_t pid);
/// Device configuration as capture-header pairs (bias.DiffBn = 0x..., early-packet, versions...).
std::vector<std::pair<std::string, std::string>> davis_config_pairs(const DavisSection& section,
                                                                    const DavisDeviceInfo& info);
/// The pairs every model's header starts with: USB id, bus:address, versions, chip, clocks, model.
std::vector<std::pair<std::string, std::string>> davis_identity_pairs(const DavisDeviceInfo& info);
/// The missing-camera message: VID/PID in 0x and lsusb form, the serial when configured, how we wait.
std::string davis_missing_message(const std::string& serial, bool hotplug, double reconnect_period_s);

/// Completion status of one transfer, control or bulk (the port maps its USB stack's codes to it).
enum class DavisTransferStatus : std::uint8_t {
  kCompleted,
  kTimedOut,
  kCancelled,
  kStall,
  kNoDevice,  ///< the device is gone (unplugged), or nothing is open
  kOverflow,
  kError
};
std::string_view to_string(DavisTransferStatus s) noexcept;

/// Driver states. missing: never seen since start; opening: probing + configuring;
/// streaming: configured, transfers cycling; lost: failed, waiting for in-flight
/// transfers to come back; waiting: released, waiting for hotplug / rescan.
enum class DavisState : std::uint8_t { kStopped, kMissing, kOpening, kStreaming, kLost, kWaiting };
enum class DavisEvent : std::uint8_t {
  kStart,       ///< start()
  kNotFound,    ///< a scan found no (openable) camera
  kFound,       ///< a camera was opened and claimed
  kConfigured,  ///< the start sequence completed
  kFailure,     ///< a transfer / control request failed, or the device was rejected
  kDrained,     ///< no transfer is in flight any more (after kFailure)
  kStop,        ///< stop()
};
std::string_view to_string(DavisState s) noexcept;
/// The transition table (pure). Events that do not apply in a state leave it unchanged.
DavisState davis_next_state(DavisState s, DavisEvent e) noexcept;

namespace dvx {
// The DVXplorer halves of the functions above (src/runtime/dvxplorer_protocol.cpp).
void apply_probe(DavisDeviceInfo& info, std::span<const std::uint32_t> values) noexcept;
std::string check_device(const DavisDeviceInfo& info);
std::vector<DavisStep> start_steps(const DavisSection& section, const DavisDeviceInfo& info);
std::vector<std::pair<std::string, std::string>> config_pairs(const DavisSection& section, const DavisDeviceInfo& info);
}  // namespace dvx

}  // namespace horizon::runtime
