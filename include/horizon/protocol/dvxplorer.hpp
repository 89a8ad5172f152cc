// horizon/protocol/dvxplorer.hpp — the DVXplorer's USB facts: ids, probe, sensor registers, start tables.
//
// The DVXplorer and DVXplorer Lite share the DAVIS family's USB protocol (VID 0x152A, vendor
// request 0xBF for one register, 0xC2 for several, FPGA modules MUX 0, DVS 1, IMU 3,
// EXTINPUT 4, SYSINFO 6, USB 9, the 16-bit event words on bulk IN 0x82) but have their own
// product id (0x8419), no APS, a Bosch IMU, a Samsung DVS sensor configured register by
// register through module 5 (the 16-bit register address in wIndex, one byte of value), and
// their own event format (8-pixel groups: protocol/davis_wire.hpp, WireFormat::kDvxplorer).
// What each write does: docs/dvxplorer.md. Freestanding, header-only,
// constexpr.
#pragma once

#include <array>
#include <cstdint>

#include "horizon/protocol/davis_registers.hpp"

namespace horizon::protocol::dvxplorer {

using davis::ParamAddress;
using davis::ParamWrite;

inline constexpr std::uint16_t kPid = 0x8419;
inline constexpr std::uint32_t kChipDvxplorer = 20;      ///< 640 × 480
inline constexpr std::uint32_t kChipDvxplorerLite = 19;  ///< 320 × 240
inline constexpr std::uint32_t kLogicVersion = 18, kMinLogicPatch = 2, kMinFirmware = 8;

/// Module 5 is the sensor itself: wIndex is a 16-bit sensor register address.
inline constexpr std::uint8_t kModSensor = 5;

/// One sensor register write (module 5): a 16-bit address and one byte.
struct SensorWrite {
  std::uint16_t reg = 0;
  std::uint8_t value = 0;
  friend constexpr bool operator==(const SensorWrite&, const SensorWrite&) = default;
};

namespace reg {  // the sensor registers horizon writes
inline constexpr std::uint16_t kBiasRangeLogSfOnRst = 0x000B, kBiasRangeLogaLogdMonitor = 0x000C, kBiasOtpTrim = 0x000D,
                               kBiasPinsDbgp = 0x000F, kBiasPinsDbgn = 0x0010, kBiasLevelSfOff = 0x0012,
                               kBiasPinsBufp = 0x0013, kBiasPinsBufn = 0x0014, kBiasPinsDob = 0x0015, kBiasAmp = 0x0018,
                               kBiasOn = 0x001C, kBiasOff = 0x001E;
inline constexpr std::uint16_t kControlMode = 0x3000, kClockDividerSys = 0x3011, kParallelOutControl = 0x3019,
                               kParallelOutEnable = 0x301E, kPacketFormat = 0x3067;
inline constexpr std::uint16_t kDigitalEnable = 0x3200, kDigitalRestart = 0x3201, kDualBinning = 0x3202,
                               kSubsampleRatio = 0x3204, kAreaBlock = 0x3205, kTimestampSubunit = 0x3234,
                               kFirstSelxStart = 0x323C, kGhCount = 0x3240, kGhCountFine = 0x3243, kGrsCount = 0x3244,
                               kGrsCountFine = 0x3247, kGlobalResetReadout = 0x3248, kNextGhCount = 0x324B,
                               kSelxWidth = 0x324C, kAyStart = 0x324E, kAyEnd = 0x324F, kMaxEventNum = 0x3251,
                               kRStart = 0x3253, kREnd = 0x3254, kModeControl = 0x3255, kGrsEnd = 0x3256,
                               kGrsEndFine = 0x3259, kFixedReadTime = 0x325C, kReadTimeInterval = 0x325D,
                               kExternalTrigger = 0x3260, kNextSelxStart = 0x3261, kBootSequence = 0x3266;
inline constexpr std::uint16_t kCropperBypass = 0x3300, kCropperYStartGroup = 0x3301, kCropperYStartMask = 0x3302,
                               kCropperYEndGroup = 0x3303, kCropperYEndMask = 0x3304, kCropperXStart = 0x3305,
                               kCropperXEnd = 0x3307, kActivityDecisionBypass = 0x3500, kSpatialHistogramOff = 0x3600;
}  // namespace reg

/// CONTROL_MODE values.
inline constexpr std::uint8_t kModeOff = 0, kModeStream = 2;
/// DIGITAL_ENABLE bits that switch *off* subsampling and area blocking when set.
inline constexpr std::uint8_t kDigitalEnableNoSubsample = 0x04, kDigitalEnableNoAreaBlock = 0x02;

/// Read at open, in this order: the DAVIS probe (versions, clocks, the DVS size and
/// orientation, the statistics flags) without the registers a DVXplorer lacks (the ADC clock:
/// no APS; the background-activity filter flag), then the two sensor registers below.
inline constexpr std::array<ParamAddress, 12> kProbeParams = [] {
  std::array<ParamAddress, 12> out{};
  std::size_t n = 0;
  for (const ParamAddress& a : davis::kProbeParams) {
    const bool adc = a == ParamAddress{davis::kModSysInfo, davis::sysinfo::kAdcClock};
    const bool ba = a == ParamAddress{davis::kModDvs, davis::dvs::kHasBackgroundActivityFilter};
    if (!adc && !ba && n < out.size()) out[n++] = a;
  }
  return out;
}();
/// The two sensor registers read (module 5) after kProbeParams, in this order.
inline constexpr std::array<std::uint16_t, 2> kProbeSensorRegs{reg::kDigitalEnable, reg::kSubsampleRatio};

/// After RUN_CHIP and 10 ms: bias reset and enable, the default ("simple default") biases,
/// system settings (clock divider, parallel output, MGROUP packet format), digital settings,
/// the fine clock counts, histogram off.
inline constexpr std::array<SensorWrite, 22> kSensorInit{{
    {reg::kBiasOtpTrim, 0x24},
    {reg::kBiasPinsDbgp, 0x07},
    {reg::kBiasPinsDbgn, 0xFF},
    {reg::kBiasPinsBufp, 0x03},
    {reg::kBiasPinsBufn, 0x7F},
    {reg::kBiasPinsDob, 0x00},
    {reg::kBiasAmp, 0x04},
    {reg::kBiasRangeLogaLogdMonitor, 0x14},
    {reg::kBiasRangeLogSfOnRst, 0x06},
    {reg::kBiasLevelSfOff, 0x7D},
    {reg::kBiasOn, 0x00},
    {reg::kBiasOff, 0x08},
    {reg::kClockDividerSys, 0xA0},
    {reg::kParallelOutControl, 0x00},
    {reg::kParallelOutEnable, 0x01},
    {reg::kPacketFormat, 0x80},
    {reg::kTimestampSubunit, 0x31},
    {reg::kModeControl, 0x0C},
    {reg::kBootSequence, 0x08},
    {reg::kGhCountFine, 50},
    {reg::kGrsCountFine, 50},
    {reg::kGrsEndFine, 50},
}};

/// The readout defaults: external trigger resets the timestamp, global hold on and reset off
/// (MODE_CONTROL 0x0D), no reset during readout, no fixed read time, the packet format plain
/// (0x80: MGROUP, no flattening, both polarities), the readout timings, cropper and activity
/// decision bypassed, spatial histogram off. The area blocks, DIGITAL_ENABLE, SUBSAMPLE_RATIO
/// and the dual binning are added by the start sequence (they depend on the probe).
inline constexpr std::array<SensorWrite, 29> kSensorDefaults{{
    {reg::kExternalTrigger, 0},
    {reg::kModeControl, 0x0D},
    {reg::kGlobalResetReadout, 0},
    {reg::kFixedReadTime, 0},
    {reg::kPacketFormat, 0x80},
    {reg::kGhCount, 0x00},
    {reg::kGhCount + 1, 0x00},
    {reg::kGhCount + 2, 0x02},
    {reg::kGrsCount, 0x00},
    {reg::kGrsCount + 1, 0x00},
    {reg::kGrsCount + 2, 0x00},
    {reg::kGrsEnd, 0x00},
    {reg::kGrsEnd + 1, 0x00},
    {reg::kGrsEnd + 2, 0x01},
    {reg::kFirstSelxStart, 4},
    {reg::kSelxWidth, 6},
    {reg::kAyStart, 4},
    {reg::kAyEnd, 6},
    {reg::kRStart, 8},
    {reg::kREnd, 10},
    {reg::kNextSelxStart, 0},
    {reg::kNextSelxStart + 1, 15},
    {reg::kMaxEventNum, 10},
    {reg::kNextGhCount, 10},
    {reg::kReadTimeInterval, 0xBB},
    {reg::kReadTimeInterval + 1, 0x80},
    {reg::kCropperBypass, 1},
    {reg::kActivityDecisionBypass, 1},
    {reg::kSpatialHistogramOff, 1},
}};
/// The restart of the readout after the configuration.
inline constexpr SensorWrite kRestart{reg::kDigitalRestart, 0x02};
/// Area blocks: 20 pairs from kAreaBlock, 0x7FFF each (nothing blocked).
inline constexpr std::size_t kAreaBlocks = 20;

/// FPGA defaults: no timestamp reset, drop external input and DVS data on a USB stall (horizon
/// wants fresh events, as on the DAVIS), the
/// IMU at 800 Hz, normal filter, ±4 g and ±500 °/s (Bosch codes), external input off.
inline constexpr std::array<ParamWrite, 9> kFpgaDefaults{{
    {davis::kModMux, davis::mux::kTimestampReset, 0},
    {davis::kModMux, davis::mux::kDropExtInputOnTransferStall, 1},
    {davis::kModMux, davis::mux::kDropDvsOnTransferStall, 1},
    {davis::kModImu, 5, 6},   // ACCEL_DATA_RATE: 800 Hz
    {davis::kModImu, 6, 2},   // ACCEL_FILTER: normal
    {davis::kModImu, 7, 1},   // ACCEL_RANGE: ±4 g
    {davis::kModImu, 8, 5},   // GYRO_DATA_RATE: 800 Hz
    {davis::kModImu, 9, 2},   // GYRO_FILTER: normal
    {davis::kModImu, 10, 2},  // GYRO_RANGE: ±500 °/s
}};
/// All off (no APS module on a DVXplorer), before the transfers start and at stop.
inline constexpr std::array<ParamWrite, 8> kAllOff{{
    {davis::kModDvs, davis::dvs::kRun, 0},
    {davis::kModImu, davis::imu::kRunAccelerometer, 0},
    {davis::kModImu, davis::imu::kRunGyroscope, 0},
    {davis::kModImu, davis::imu::kRunTemperature, 0},
    {davis::kModExtInput, davis::extinput::kRunDetector, 0},
    {davis::kModMux, davis::mux::kRun, 0},
    {davis::kModMux, davis::mux::kTimestampRun, 0},
    {davis::kModUsb, davis::usb::kRun, 0},
}};

/// "DVXplorer" / "DVXplorer Lite" for a chip id, nullptr for another.
constexpr const char* model_name(std::uint32_t chip_id) noexcept {
  if (chip_id == kChipDvxplorer) return "DVXplorer";
  if (chip_id == kChipDvxplorerLite) return "DVXplorer Lite";
  return nullptr;
}

/// SUBSAMPLE_RATIO with no subsampling: the Lite's sensor counts its ratio from 1 (the field
/// value 1 means "every pixel" there), the full sensor's from 0; bits 0-2 horizontal, 3-5 vertical.
constexpr std::uint8_t subsample_none(std::uint32_t chip_id, std::uint32_t current) noexcept {
  const std::uint32_t field = chip_id == kChipDvxplorerLite ? 1U : 0U;
  return static_cast<std::uint8_t>((current & ~0x3FU) | (field << 3) | field);
}

}  // namespace horizon::protocol::dvxplorer
