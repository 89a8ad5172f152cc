// src/runtime/dvxplorer_protocol.cpp — the DVXplorer's probe, checks, start sequence and header pairs.
//
// The DVXplorer halves of davis_protocol.hpp's functions (davis_is_dvxplorer() picks them):
// the tables are protocol/dvxplorer.hpp's, the facts docs/dvxplorer.md's.
#include <fmt/format.h>

#include <algorithm>

#include "horizon/runtime/davis_protocol.hpp"

namespace horizon::runtime::dvx {
namespace {
namespace pd = protocol::davis;
namespace x = protocol::dvxplorer;
using K = DavisStep::Kind;

// Index of each kProbeParams entry (then the sensor registers).
enum Probe : std::size_t {
  kLogicVersion,
  kLogicPatch,
  kChipId,
  kDeviceIsMaster,
  kLogicClock,
  kUsbClock,
  kClockDeviation,
  kColumns,
  kRows,
  kOrientation,
  kMuxHasStatistics,
  kDvsHasStatistics,
  kDigitalEnable,
  kSubsampleRatio,
  kProbeCount
};
static_assert(kProbeCount == x::kProbeParams.size() + x::kProbeSensorRegs.size());

void add_sensor(std::vector<DavisStep>& steps, const x::SensorWrite& w, const std::string& what) {
  steps.push_back({K::kControl, davis::sensor_write(w.reg, w.value), 0, what});
}

void add_sensor_table(std::vector<DavisStep>& steps, std::span<const x::SensorWrite> table, const std::string& what) {
  for (const x::SensorWrite& w : table) add_sensor(steps, w, what);
}

void add_multiple(std::vector<DavisStep>& steps, std::span<const pd::ParamWrite> writes, const std::string& what) {
  for (std::size_t i = 0; i < writes.size(); i += pd::kMaxRecords) {
    const std::size_t n = std::min(writes.size() - i, pd::kMaxRecords);
    steps.push_back({K::kControl, davis::config_write_multiple(writes.subspan(i, n)), 0, what});
  }
}

// The probe-dependent sensor registers: area blocks all open, dual binning off (not on the Lite),
// subsampling and area blocking switched off in DIGITAL_ENABLE, no subsampling.
std::vector<x::SensorWrite> sensor_dependent(const DavisDeviceInfo& info) {
  std::vector<x::SensorWrite> w;
  for (std::size_t i = 0; i < x::kAreaBlocks; ++i) {
    const auto reg = static_cast<std::uint16_t>(x::reg::kAreaBlock + 2 * i);
    w.push_back({reg, 0x7F});
    w.push_back({static_cast<std::uint16_t>(reg + 1), 0xFF});
  }
  if (info.chip_id != x::kChipDvxplorerLite) w.push_back({x::reg::kDualBinning, 0x00});
  w.push_back(
      {x::reg::kDigitalEnable, static_cast<std::uint8_t>((info.digital_enable & 0xFFU) | x::kDigitalEnableNoSubsample |
                                                         x::kDigitalEnableNoAreaBlock)});
  w.push_back({x::reg::kSubsampleRatio, x::subsample_none(info.chip_id, info.subsample_ratio)});
  return w;
}

// The cropper's window, the whole array (the cropper is bypassed, the window set all the same):
// rows from group 0 (mask all) to the last row's group (mask up to its row), columns 0..W-1.
std::vector<x::SensorWrite> cropper_window(const DavisDeviceInfo& info) {
  namespace r = x::reg;
  const int last_row = std::max<int>(info.height, 1) - 1;
  const auto last_col = static_cast<std::uint16_t>(std::max<int>(info.width, 1) - 1);
  return {{r::kCropperYStartGroup, 0},
          {r::kCropperYStartMask, 0xFF},
          {r::kCropperYEndGroup, static_cast<std::uint8_t>(last_row / 8)},
          {r::kCropperYEndMask, static_cast<std::uint8_t>(0xFF >> (7 - last_row % 8))},
          {r::kCropperXStart, 0},
          {r::kCropperXStart + 1, 0},
          {r::kCropperXEnd, static_cast<std::uint8_t>(last_col >> 8)},
          {r::kCropperXEnd + 1, static_cast<std::uint8_t>(last_col & 0xFF)}};
}
}  // namespace

void apply_probe(DavisDeviceInfo& d, std::span<const std::uint32_t> v) noexcept {
  if (v.size() != kProbeCount) return;
  d.logic_version = v[kLogicVersion];
  d.logic_patch = v[kLogicPatch];
  d.chip_id = v[kChipId];
  d.device_is_master = v[kDeviceIsMaster];
  d.logic_clock_mhz = v[kLogicClock];
  d.adc_clock_mhz = 0;  // no APS
  d.usb_clock_mhz = v[kUsbClock];
  d.clock_deviation_x1000 = v[kClockDeviation];
  d.invert_xy = (v[kOrientation] & pd::dvs::kOrientationInvertXY) != 0;
  const auto cols = static_cast<std::uint16_t>(std::min<std::uint32_t>(v[kColumns], 0xFFFF));
  const auto rows = static_cast<std::uint16_t>(std::min<std::uint32_t>(v[kRows], 0xFFFF));
  d.width = d.invert_xy ? rows : cols;
  d.height = d.invert_xy ? cols : rows;
  d.mux_has_statistics = v[kMuxHasStatistics] != 0;
  d.dvs_has_statistics = v[kDvsHasStatistics] != 0;
  d.dvs_has_ba_filter = false;
  d.digital_enable = v[kDigitalEnable];
  d.subsample_ratio = v[kSubsampleRatio];
}

std::string check_device(const DavisDeviceInfo& d) {
  if (d.logic_version != x::kLogicVersion)
    return fmt::format("FPGA logic version {} (this driver supports logic {})", d.logic_version, x::kLogicVersion);
  if (d.logic_patch < x::kMinLogicPatch)
    return fmt::format("FPGA logic patch {} (needs ≥ {})", d.logic_patch, x::kMinLogicPatch);
  if (d.firmware_version < x::kMinFirmware)
    return fmt::format("FX3 firmware version {} (needs ≥ {}; update with iniVation's flashy)", d.firmware_version,
                       x::kMinFirmware);
  if (x::model_name(d.chip_id) == nullptr)
    return fmt::format("chip id {} is not supported (DVXplorer {}, DVXplorer Lite {})", d.chip_id, x::kChipDvxplorer,
                       x::kChipDvxplorerLite);
  // The event format addresses columns with 10 bits and rows in 64 groups of 8.
  if (d.width == 0 || d.height == 0 || d.width > 1024 || d.height > 512 || d.invert_xy)
    return fmt::format("DVS size {}x{}{} reported by the device is not usable", d.width, d.height,
                       d.invert_xy ? " (rows and columns swapped)" : "");
  if (d.usb_clock_mhz == 0 || d.clock_deviation_x1000 == 0)
    return fmt::format("SYSINFO USB clock {} MHz / deviation {} (cannot compute the early-packet delay)",
                       d.usb_clock_mhz, d.clock_deviation_x1000);
  return {};
}

std::vector<DavisStep> start_steps(const DavisSection& s, const DavisDeviceInfo& info) {
  std::vector<DavisStep> steps;
  steps.push_back({K::kControl, davis::config_write(pd::kRunChip.module, pd::kRunChip.param, 1), 0,
                   "sensor out of reset (RUN_CHIP)"});
  steps.push_back({K::kDelay, {}, 10, "sensor start"});
  add_sensor_table(steps, x::kSensorInit, "sensor biases and system settings");
  add_multiple(steps, x::kFpgaDefaults, "FPGA configuration");
  steps.push_back({K::kControl,
                   davis::config_write(
                       pd::kModUsb, pd::usb::kEarlyPacketDelay,
                       pd::early_packet_cycles(s.early_packet_slices, info.usb_clock_mhz, info.clock_deviation_x1000)),
                   0, fmt::format("early-packet delay {} × 125 µs", s.early_packet_slices)});
  add_sensor_table(steps, x::kSensorDefaults, "sensor readout defaults");
  add_sensor_table(steps, cropper_window(info), "sensor cropper window");
  add_sensor_table(steps, sensor_dependent(info), "sensor area blocks and subsampling");
  add_sensor(steps, x::kRestart, "sensor readout restart");
  add_multiple(steps, x::kAllOff, "all off");
  steps.push_back({K::kDelay, {}, 10, "FPGA buffers drain"});
  steps.push_back(
      {K::kStartTransfers, {}, 0, fmt::format("{} bulk transfers of {} bytes on 0x82", s.transfers, s.transfer_bytes)});
  add_multiple(steps, pd::kRunUsbTimestampMux, "USB, timestamp and multiplexer run");
  steps.push_back({K::kDelay, {}, 50, "multiplexer start"});
  std::vector<pd::ParamWrite> run{pd::kRunDvs};
  if (s.imu)
    for (const pd::ParamWrite& w : pd::kRunImu) run.push_back(w);
  add_multiple(steps, run, s.imu ? "DVS (+IMU) run" : "DVS run");
  add_sensor(steps, {x::reg::kControlMode, x::kModeStream}, "sensor streaming (CONTROL_MODE)");
  return steps;
}

std::vector<std::pair<std::string, std::string>> config_pairs(const DavisSection& s, const DavisDeviceInfo& d) {
  std::vector<std::pair<std::string, std::string>> c = davis_identity_pairs(d);
  for (const x::SensorWrite& w : x::kSensorInit)
    c.emplace_back(fmt::format("sensor.0x{:04X}", w.reg), fmt::format("0x{:02X}", w.value));
  c.emplace_back("early_packet_slices", std::to_string(s.early_packet_slices));
  c.emplace_back("transfers", std::to_string(s.transfers));
  c.emplace_back("transfer_bytes", std::to_string(s.transfer_bytes));
  c.emplace_back("dvs", "on");
  c.emplace_back("event_format", "dvxplorer (8-pixel groups)");
  c.emplace_back("imu", s.imu ? "on" : "off");
  return c;
}

}  // namespace horizon::runtime::dvx
