// src/runtime/davis_protocol.cpp — DAVIS requests, probe, start sequence, header pairs, states.
#include "horizon/runtime/davis_protocol.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <array>
#include <stdexcept>

namespace horizon::runtime {
namespace pd = protocol::davis;

namespace davis {

ControlRequest config_write(std::uint8_t module, std::uint8_t param, std::uint32_t value) {
  ControlRequest r{pd::kRequestTypeOut, pd::kRequestConfig, module, param, std::vector<std::uint8_t>(pd::kValueBytes)};
  pd::put_be32(value, r.data.data());
  return r;
}

ControlRequest config_read(std::uint8_t module, std::uint8_t param) {
  return ControlRequest{pd::kRequestTypeIn, pd::kRequestConfig, module, param,
                        std::vector<std::uint8_t>(pd::kValueBytes, 0)};
}

ControlRequest sensor_write(std::uint16_t reg, std::uint8_t value) {
  ControlRequest r = config_write(protocol::dvxplorer::kModSensor, 0, value);
  r.index = reg;
  return r;
}

ControlRequest sensor_read(std::uint16_t reg) {
  ControlRequest r = config_read(protocol::dvxplorer::kModSensor, 0);
  r.index = reg;
  return r;
}

ControlRequest config_write_multiple(std::span<const ParamWrite> writes) {
  if (writes.empty() || writes.size() > pd::kMaxRecords)
    throw std::invalid_argument(fmt::format("config_write_multiple: {} records (1..{} fit one 512-byte request)",
                                            writes.size(), pd::kMaxRecords));
  ControlRequest r{pd::kRequestTypeOut, pd::kRequestConfigMultiple, static_cast<std::uint16_t>(writes.size()), 0,
                   std::vector<std::uint8_t>(writes.size() * pd::kRecordBytes)};
  (void)pd::encode_records(writes, r.data);
  return r;
}

std::string check_versions(std::uint16_t pid, std::uint32_t logic_version, std::uint32_t logic_patch,
                           std::uint32_t firmware_version, std::uint32_t chip_id) {
  const bool fx3 = pid == pd::kPidFx3;
  if (pid != pd::kPidFx2 && pid != pd::kPidFx3)
    return fmt::format("PID 0x{:04X} is not a DAVIS (0x{:04X} / 0x{:04X})", pid, pd::kPidFx2, pd::kPidFx3);
  const std::uint32_t min_fw = fx3 ? pd::kMinFirmwareFx3 : pd::kMinFirmwareFx2;
  if (logic_version != pd::kLogicVersion)
    return fmt::format("FPGA logic version {} (this driver supports logic {})", logic_version, pd::kLogicVersion);
  if (logic_patch < pd::kMinLogicPatch)
    return fmt::format("FPGA logic patch {} (needs ≥ {})", logic_patch, pd::kMinLogicPatch);
  if (firmware_version < min_fw)
    return fmt::format("{} firmware version {} (needs ≥ {}; update with iniVation's flashy)", fx3 ? "FX3" : "FX2",
                       firmware_version, min_fw);
  if (model_for_chip(chip_id) == nullptr)
    return fmt::format("chip id {} is not supported (DAVIS240C 2, DAVIS346A 4, DAVIS346B 5, DAVIS346C 9)", chip_id);
  return {};
}

const pd::DavisModel* model_for_chip(std::uint32_t chip_id) noexcept {
  static constexpr std::array<const pd::DavisModel*, 4> kModels{&pd::kDavis240c, &pd::kDavis346a, &pd::kDavis346b,
                                                                &pd::kDavis346c};
  for (const pd::DavisModel* m : kModels)
    if (m->chip_id == chip_id) return m;
  return nullptr;
}

}  // namespace davis

namespace {
using davis::ParamWrite;

// Splits into 0xC2 requests of at most 85 records (one 512-byte control transfer each).
void add_multiple(std::vector<DavisStep>& steps, std::span<const ParamWrite> writes, const std::string& what) {
  for (std::size_t i = 0; i < writes.size(); i += pd::kMaxRecords) {
    const std::size_t n = std::min(writes.size() - i, pd::kMaxRecords);
    steps.push_back({DavisStep::Kind::kControl, davis::config_write_multiple(writes.subspan(i, n)), 0, what});
  }
}

void append(std::vector<ParamWrite>& w, std::span<const ParamWrite> more) {
  for (const ParamWrite& x : more) w.push_back(x);
}

// The model's biases, then its chip configuration (module 5), in table order.
std::vector<ParamWrite> model_writes(const pd::DavisModel& m) {
  std::vector<ParamWrite> w;
  for (const pd::NamedRegister& r : m.biases) w.push_back({pd::kModBias, r.param, r.value});
  for (const pd::NamedRegister& r : m.chip_config) w.push_back({pd::kModBias, r.param, r.value});
  return w;
}

// The FPGA defaults that matter for a DVS stream (+ BA filter when present, IMU ranges when asked).
std::vector<ParamWrite> fpga_writes(const DavisSection& s, const DavisDeviceInfo& info) {
  std::vector<ParamWrite> w;
  append(w, pd::kFpgaDefaults);
  if (info.dvs_has_ba_filter) append(w, pd::kBackgroundActivityFilterOn);
  if (s.imu) append(w, pd::kImuDefaults);
  return w;
}

std::vector<ParamWrite> sensor_run_writes(const DavisSection& s) {
  std::vector<ParamWrite> w{pd::kRunDvs};
  if (s.aps) w.push_back(pd::kRunAps);
  if (s.imu) append(w, pd::kRunImu);
  return w;
}

std::uint32_t early_cycles(const DavisSection& s, const DavisDeviceInfo& info) {
  return pd::early_packet_cycles(s.early_packet_slices, info.usb_clock_mhz, info.clock_deviation_x1000);
}

const char* pid_name(std::uint16_t pid) { return pid == pd::kPidFx3 ? "FX3" : "FX2"; }
}  // namespace

const pd::DavisModel& davis_model(const DavisDeviceInfo& info) noexcept {
  const pd::DavisModel* m = davis::model_for_chip(info.chip_id);
  return m != nullptr ? *m : pd::kDavis240c;
}

std::span<const davis::ParamAddress> davis_probe_params() noexcept { return pd::kProbeParams; }

std::vector<davis::ControlRequest> davis_probe_requests(std::uint16_t pid) {
  namespace x = protocol::dvxplorer;
  std::vector<davis::ControlRequest> r;
  if (pid == x::kPid) {
    for (const davis::ParamAddress& a : x::kProbeParams) r.push_back(davis::config_read(a.module, a.param));
    for (const std::uint16_t reg : x::kProbeSensorRegs) r.push_back(davis::sensor_read(reg));
    return r;
  }
  for (const davis::ParamAddress& a : pd::kProbeParams) r.push_back(davis::config_read(a.module, a.param));
  return r;
}

std::string davis_model_name(const DavisDeviceInfo& info) {
  if (davis_is_dvxplorer(info)) {
    const char* n = protocol::dvxplorer::model_name(info.chip_id);
    return n != nullptr ? std::string(n) : fmt::format("DVXplorer (chip {})", info.chip_id);
  }
  return davis_model(info).name;
}

const char* davis_usb_chip(std::uint16_t pid) noexcept { return pid == pd::kPidFx2 ? "FX2" : "FX3"; }

void davis_apply_probe(DavisDeviceInfo& d, std::span<const std::uint32_t> v) noexcept {
  namespace i = pd::probe_index;
  if (davis_is_dvxplorer(d)) {
    dvx::apply_probe(d, v);
    return;
  }
  if (v.size() != pd::kProbeParams.size()) return;
  d.logic_version = v[i::kLogicVersion];
  d.logic_patch = v[i::kLogicPatch];
  d.chip_id = v[i::kChipId];
  d.device_is_master = v[i::kDeviceIsMaster];
  d.logic_clock_mhz = v[i::kLogicClock];
  d.adc_clock_mhz = v[i::kAdcClock];
  d.usb_clock_mhz = v[i::kUsbClock];
  d.clock_deviation_x1000 = v[i::kClockDeviation];
  d.invert_xy = (v[i::kOrientation] & pd::dvs::kOrientationInvertXY) != 0;
  const auto cols = static_cast<std::uint16_t>(std::min<std::uint32_t>(v[i::kColumns], 0xFFFF));
  const auto rows = static_cast<std::uint16_t>(std::min<std::uint32_t>(v[i::kRows], 0xFFFF));
  d.width = d.invert_xy ? rows : cols;
  d.height = d.invert_xy ? cols : rows;
  d.mux_has_statistics = v[i::kMuxHasStatistics] != 0;
  d.dvs_has_statistics = v[i::kDvsHasStatistics] != 0;
  d.dvs_has_ba_filter = v[i::kDvsHasBackgroundActivityFilter] != 0;
}

std::string davis_check_device(const DavisDeviceInfo& d) {
  if (davis_is_dvxplorer(d)) return dvx::check_device(d);
  std::string why = davis::check_versions(d.pid, d.logic_version, d.logic_patch, d.firmware_version, d.chip_id);
  if (!why.empty()) return why;
  if (d.width == 0 || d.height == 0 || d.width > 4096 || d.height > 4096)
    return fmt::format("DVS size {}x{} reported by the device is not usable", d.width, d.height);
  if (d.usb_clock_mhz == 0 || d.clock_deviation_x1000 == 0)
    return fmt::format("SYSINFO USB clock {} MHz / deviation {} (cannot compute the early-packet delay)",
                       d.usb_clock_mhz, d.clock_deviation_x1000);
  return {};
}

std::vector<DavisStep> davis_start_steps(const DavisSection& s, const DavisDeviceInfo& info) {
  if (davis_is_dvxplorer(info)) return dvx::start_steps(s, info);
  using K = DavisStep::Kind;
  std::vector<DavisStep> steps;
  add_multiple(steps, model_writes(davis_model(info)), "biases and chip configuration");
  add_multiple(steps, fpga_writes(s, info), "FPGA configuration");
  steps.push_back({K::kControl, davis::config_write(pd::kModUsb, pd::usb::kEarlyPacketDelay, early_cycles(s, info)), 0,
                   fmt::format("early-packet delay {} × 125 µs", s.early_packet_slices)});
  add_multiple(steps, pd::kAllOff, "all off");
  steps.push_back({K::kDelay, {}, 10, "FPGA buffers drain"});
  steps.push_back(
      {K::kStartTransfers, {}, 0, fmt::format("{} bulk transfers of {} bytes on 0x82", s.transfers, s.transfer_bytes)});
  steps.push_back({K::kControl, davis::config_write(pd::kRunChip.module, pd::kRunChip.param, pd::kRunChip.value), 0,
                   "chip power (RUN_CHIP)"});
  steps.push_back({K::kDelay, {}, 200, "biases settle"});
  add_multiple(steps, pd::kRunUsbTimestampMux, "USB, timestamp and multiplexer run");
  steps.push_back({K::kDelay, {}, 50, "multiplexer start"});
  add_multiple(steps, sensor_run_writes(s), s.aps || s.imu ? "DVS (+APS/IMU) run" : "DVS run");
  return steps;
}

std::vector<std::pair<std::string, std::string>> davis_identity_pairs(const DavisDeviceInfo& d) {
  std::vector<std::pair<std::string, std::string>> c;
  c.emplace_back("usb.pid",
                 fmt::format("0x{:04X} ({})", d.pid, davis_is_dvxplorer(d) ? "FX3, DVXplorer" : pid_name(d.pid)));
  c.emplace_back("usb.bus_address", fmt::format("{}:{}", d.bus, d.address));
  c.emplace_back("firmware_version", std::to_string(d.firmware_version));
  c.emplace_back("logic_version", fmt::format("{}.{}", d.logic_version, d.logic_patch));
  c.emplace_back("chip_id", std::to_string(d.chip_id));
  c.emplace_back("clock.logic_mhz", std::to_string(d.logic_clock_mhz));
  c.emplace_back("clock.usb_mhz", std::to_string(d.usb_clock_mhz));
  c.emplace_back("clock.deviation_x1000", std::to_string(d.clock_deviation_x1000));
  c.emplace_back("model", davis_model_name(d));
  return c;
}

davis::ControlRequest davis_stop_request() { return davis::config_write_multiple(pd::kAllOff); }

davis::ControlRequest davis_stop_request(std::uint16_t pid) {
  return pid == protocol::dvxplorer::kPid ? davis::config_write_multiple(protocol::dvxplorer::kAllOff)
                                          : davis_stop_request();
}

std::vector<std::pair<std::string, std::string>> davis_config_pairs(const DavisSection& s, const DavisDeviceInfo& d) {
  if (davis_is_dvxplorer(d)) return dvx::config_pairs(s, d);
  std::vector<std::pair<std::string, std::string>> c = davis_identity_pairs(d);
  for (const pd::NamedRegister& r : davis_model(d).biases)
    c.emplace_back(fmt::format("bias.{}", r.name), fmt::format("0x{:04X}", r.value));
  for (const pd::NamedRegister& r : davis_model(d).chip_config)
    c.emplace_back(fmt::format("chip.{}", r.name), fmt::format("0x{:04X}", r.value));
  c.emplace_back("early_packet_slices", std::to_string(s.early_packet_slices));
  c.emplace_back("early_packet_cycles", std::to_string(early_cycles(s, d)));
  c.emplace_back("transfers", std::to_string(s.transfers));
  c.emplace_back("transfer_bytes", std::to_string(s.transfer_bytes));
  c.emplace_back("dvs", "on");
  c.emplace_back("aps", s.aps ? "on" : "off");
  c.emplace_back("imu", s.imu ? "on" : "off");
  c.emplace_back("background_activity_filter", d.dvs_has_ba_filter ? "on, 2 ms" : "not present");
  return c;
}

std::string davis_missing_message(const std::string& serial, bool hotplug, double reconnect_period_s) {
  return fmt::format(
      "no DAVIS camera found (USB VID 0x{:04X}, PID 0x{:04X} FX2 / 0x{:04X} FX3 / 0x{:04X} DVXplorer — lsusb "
      "{:04x}:{:04x} / {:04x}:{:04x} / {:04x}:{:04x}{}); {}",
      pd::kVid, pd::kPidFx2, pd::kPidFx3, protocol::dvxplorer::kPid, pd::kVid, pd::kPidFx2, pd::kVid, pd::kPidFx3,
      pd::kVid, protocol::dvxplorer::kPid, serial.empty() ? std::string() : fmt::format(", serial \"{}\"", serial),
      hotplug ? std::string("waiting for it to be plugged in (hotplug)")
              : fmt::format("rescanning every {:g} s", reconnect_period_s));
}

std::string_view to_string(DavisTransferStatus s) noexcept {
  switch (s) {
    case DavisTransferStatus::kCompleted: return "completed";
    case DavisTransferStatus::kTimedOut: return "timed out";
    case DavisTransferStatus::kCancelled: return "cancelled";
    case DavisTransferStatus::kStall: return "endpoint stalled";
    case DavisTransferStatus::kNoDevice: return "device gone (unplugged?)";
    case DavisTransferStatus::kOverflow: return "overflow";
    case DavisTransferStatus::kError: return "transfer error";
  }
  return "?";
}

std::string_view to_string(DavisState s) noexcept {
  switch (s) {
    case DavisState::kStopped: return "stopped";
    case DavisState::kMissing: return "missing";
    case DavisState::kOpening: return "opening";
    case DavisState::kStreaming: return "streaming";
    case DavisState::kLost: return "lost";
    case DavisState::kWaiting: return "waiting";
  }
  return "?";
}

DavisState davis_next_state(DavisState s, DavisEvent e) noexcept {
  using S = DavisState;
  using E = DavisEvent;
  if (e == E::kStop) return S::kStopped;
  switch (s) {
    case S::kStopped: return e == E::kStart ? S::kMissing : s;
    case S::kMissing:
    case S::kWaiting: return e == E::kFound ? S::kOpening : s;
    case S::kOpening:
      if (e == E::kConfigured) return S::kStreaming;
      return e == E::kFailure ? S::kLost : s;
    case S::kStreaming: return e == E::kFailure ? S::kLost : s;
    case S::kLost: return e == E::kDrained ? S::kWaiting : s;
  }
  return s;
}

}  // namespace horizon::runtime
