// horizon/protocol/davis_registers.hpp — the DAVIS family's USB identity and register map (FPGA logic 18).
//
// What the camera's side of the USB cable expects, as data: vendor and product ids, the
// vendor control requests that write and read the 32-bit (module, parameter) registers, the
// module and parameter addresses horizon uses, the record layout of a multi-write, the bias
// word encodings, the early-packet delay in USB-clock cycles, the registers read at open
// (probe) and once per second (drop statistics), and the fixed write lists of the start
// sequence (FPGA defaults, all off, run). The facts are in docs/davis-protocol.md. One camera
// model's own tables (biases, chip configuration, chip id, size) are a DavisModel
// (davis240c.hpp). Freestanding: std only, no heap, no exceptions; everything constexpr.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <span>

namespace horizon::protocol::davis {

// ---- identification
inline constexpr std::uint16_t kVid = 0x152A;        ///< iniVation
inline constexpr std::uint16_t kPidFx2 = 0x841B;     ///< DAVIS with a Cypress FX2 (USB 2.0)
inline constexpr std::uint16_t kPidFx3 = 0x841A;     ///< DAVIS with a Cypress FX3 (USB 3)
inline constexpr std::uint8_t kDataEndpoint = 0x82;  ///< bulk IN, the event stream (davis_wire.hpp)
inline constexpr std::uint8_t kInterface = 0;
inline constexpr std::uint8_t kConfiguration = 1;
inline constexpr std::uint32_t kLogicVersion = 18;  ///< the FPGA logic this protocol describes
inline constexpr std::uint32_t kMinLogicPatch = 1;
inline constexpr std::uint32_t kMinFirmwareFx2 = 4;
inline constexpr std::uint32_t kMinFirmwareFx3 = 6;

// ---- vendor control requests (endpoint 0)
inline constexpr std::uint8_t kRequestTypeOut = 0x40;         ///< OUT, vendor, device
inline constexpr std::uint8_t kRequestTypeIn = 0xC0;          ///< IN, vendor, device
inline constexpr std::uint8_t kRequestConfig = 0xBF;          ///< one register: wValue = module, wIndex = parameter
inline constexpr std::uint8_t kRequestConfigMultiple = 0xC2;  ///< wValue = N records, wIndex = 0
inline constexpr std::size_t kValueBytes = 4;                 ///< a register value, big-endian
inline constexpr std::size_t kRecordBytes = 6;                ///< module, parameter, value
inline constexpr std::size_t kMaxRecords = 85;                ///< records in one 512-byte request

// ---- modules and the parameters horizon uses
inline constexpr std::uint8_t kModMux = 0, kModDvs = 1, kModAps = 2, kModImu = 3, kModExtInput = 4, kModBias = 5,
                              kModSysInfo = 6, kModUsb = 9;
namespace mux {
inline constexpr std::uint8_t kRun = 0, kTimestampRun = 1, kTimestampReset = 2, kRunChip = 3,
                              kDropExtInputOnTransferStall = 4, kDropDvsOnTransferStall = 5, kHasStatistics = 80,
                              kStatisticsDvsDropped = 83;  ///< 64-bit: high word here, low word at + 1
}  // namespace mux
namespace dvs {
inline constexpr std::uint8_t kSizeColumns = 0, kSizeRows = 1, kOrientationInfo = 2, kRun = 3, kWaitOnTransferStall = 4,
                              kExternalAerControl = 5, kHasBackgroundActivityFilter = 30,
                              kFilterBackgroundActivity = 31, kFilterBackgroundActivityTime = 32,
                              kFilterRefractoryPeriod = 33, kFilterRefractoryPeriodTime = 34, kHasStatistics = 80,
                              kStatisticsEventsDropped = 85;  ///< 64-bit: high word here, low word at + 1
inline constexpr std::uint32_t kOrientationInvertXY = 0x4;    ///< ORIENTATION_INFO bit: columns and rows swapped
}  // namespace dvs
namespace aps {
inline constexpr std::uint8_t kRun = 4;
}  // namespace aps
namespace imu {
inline constexpr std::uint8_t kRunAccelerometer = 2, kRunGyroscope = 3, kRunTemperature = 4, kSampleRateDivider = 5,
                              kAccelDlpf = 6, kAccelFullScale = 7, kGyroDlpf = 9, kGyroFullScale = 10;
}  // namespace imu
namespace extinput {
inline constexpr std::uint8_t kRunDetector = 0;
}  // namespace extinput
namespace sysinfo {  // read-only
inline constexpr std::uint8_t kLogicVersion = 0, kChipIdentifier = 1, kDeviceIsMaster = 2, kLogicClock = 3,
                              kAdcClock = 4, kUsbClock = 5, kClockDeviation = 6, kLogicPatch = 7;
}  // namespace sysinfo
namespace usb {
inline constexpr std::uint8_t kRun = 0, kEarlyPacketDelay = 1;
}  // namespace usb

struct ParamAddress {
  std::uint8_t module = 0;
  std::uint8_t param = 0;
  friend constexpr bool operator==(const ParamAddress&, const ParamAddress&) = default;
};

struct ParamWrite {
  std::uint8_t module = 0;
  std::uint8_t param = 0;
  std::uint32_t value = 0;
  friend constexpr bool operator==(const ParamWrite&, const ParamWrite&) = default;
};

// ---- value and record encoding
constexpr void put_be32(std::uint32_t v, std::uint8_t* out) noexcept {
  out[0] = static_cast<std::uint8_t>(v >> 24);
  out[1] = static_cast<std::uint8_t>(v >> 16);
  out[2] = static_cast<std::uint8_t>(v >> 8);
  out[3] = static_cast<std::uint8_t>(v);
}
constexpr std::uint32_t be32(const std::uint8_t* p) noexcept {
  return (std::uint32_t{p[0]} << 24) | (std::uint32_t{p[1]} << 16) | (std::uint32_t{p[2]} << 8) | std::uint32_t{p[3]};
}
/// The data stage of a 0xC2 multi-write: 6 bytes per record. Returns the bytes written, or 0
/// when `writes` is empty, has more than kMaxRecords records, or does not fit `out`.
constexpr std::size_t encode_records(std::span<const ParamWrite> writes, std::span<std::uint8_t> out) noexcept {
  if (writes.empty() || writes.size() > kMaxRecords || out.size() < writes.size() * kRecordBytes) return 0;
  std::size_t n = 0;
  for (const ParamWrite& w : writes) {
    out[n] = w.module;
    out[n + 1] = w.param;
    put_be32(w.value, &out[n + 2]);
    n += kRecordBytes;
  }
  return n;
}
/// Record `i` of a 0xC2 data stage (precondition: (i + 1) × 6 ≤ data.size()).
constexpr ParamWrite decode_record(std::span<const std::uint8_t> data, std::size_t i) noexcept {
  const std::size_t o = i * kRecordBytes;
  return ParamWrite{data[o], data[o + 1], be32(&data[o + 2])};
}
/// A 64-bit statistics counter from its two registers (param = high word, param + 1 = low word).
constexpr std::uint64_t join_u64(std::uint32_t high, std::uint32_t low) noexcept {
  return (std::uint64_t{high} << 32) | low;
}

// ---- bias words (module 5)
/// Coarse-fine bias: bit 0 enabled, 1 N-type, 2 normal (not cascode), 3 normal current,
/// 11..4 fine (0..255), 14..12 coarse (0..7).
constexpr std::uint16_t coarse_fine_bias(int coarse, int fine, bool n_type, bool normal_type = true,
                                         bool enabled = true, bool normal_current = true) noexcept {
  unsigned v = 0;
  v |= enabled ? 1U : 0U;
  v |= (n_type ? 1U : 0U) << 1;
  v |= (normal_type ? 1U : 0U) << 2;
  v |= (normal_current ? 1U : 0U) << 3;
  v |= (static_cast<unsigned>(fine) & 0xFFU) << 4;
  v |= (static_cast<unsigned>(coarse) & 0x7U) << 12;
  return static_cast<std::uint16_t>(v);
}
/// The coarse-fine forms the model tables use: an N-type or P-type bias, an N-type cascode,
/// and an N-type bias switched off.
constexpr std::uint16_t n_bias(int coarse, int fine) noexcept { return coarse_fine_bias(coarse, fine, true); }
constexpr std::uint16_t p_bias(int coarse, int fine) noexcept { return coarse_fine_bias(coarse, fine, false); }
constexpr std::uint16_t n_cascode(int coarse, int fine) noexcept { return coarse_fine_bias(coarse, fine, true, false); }
constexpr std::uint16_t n_off(int coarse, int fine) noexcept {
  return coarse_fine_bias(coarse, fine, true, true, false);
}
/// Shifted-source bias in mode SHIFTED_SOURCE (bits 1..0 = 0), level SPLIT_GATE (bits 3..2 = 0):
/// reference 0..63 at bits 9..4, regulator 0..63 at bits 15..10.
constexpr std::uint16_t shifted_source_bias(int ref, int reg) noexcept {
  return static_cast<std::uint16_t>(((static_cast<unsigned>(ref) & 0x3FU) << 4) |
                                    ((static_cast<unsigned>(reg) & 0x3FU) << 10));
}

/// Voltage (VDAC) bias of the DAVIS346 family: voltage 0..63 (× VDD / 64) at bits 5..0, the
/// driving current 0..7 at bits 8..6.
constexpr std::uint16_t vdac_bias(int voltage, int current) noexcept {
  return static_cast<std::uint16_t>((static_cast<unsigned>(voltage) & 0x3FU) |
                                    ((static_cast<unsigned>(current) & 0x7U) << 6));
}

/// USB EARLY_PACKET_DELAY for logic 18: round(slices × 125 µs × USB_CLOCK [MHz] × deviation / 1000)
/// USB-clock cycles, the product computed in double precision (the deviation factor first) and
/// rounded to nearest, halves up.
constexpr std::uint32_t early_packet_cycles(int slices_125us, std::uint32_t usb_clock_mhz,
                                            std::uint32_t clock_deviation_x1000) noexcept {
  const double usb_actual_mhz =
      static_cast<double>(usb_clock_mhz) * static_cast<double>(clock_deviation_x1000) / 1000.0;
  const double cycles = static_cast<double>(slices_125us < 0 ? 0 : slices_125us) * 125.0 * usb_actual_mhz;
  if (!(cycles < 4294967295.0)) return 0xFFFFFFFFU;
  const auto whole = static_cast<std::uint32_t>(cycles);  // truncation; cycles − whole is exact
  return cycles - static_cast<double>(whole) >= 0.5 ? whole + 1 : whole;
}

// ---- registers read at open and while streaming
/// Read at open, in this order (probe_index names the positions).
inline constexpr std::array<ParamAddress, 14> kProbeParams{{
    {kModSysInfo, sysinfo::kLogicVersion},
    {kModSysInfo, sysinfo::kLogicPatch},
    {kModSysInfo, sysinfo::kChipIdentifier},
    {kModSysInfo, sysinfo::kDeviceIsMaster},
    {kModSysInfo, sysinfo::kLogicClock},
    {kModSysInfo, sysinfo::kAdcClock},
    {kModSysInfo, sysinfo::kUsbClock},
    {kModSysInfo, sysinfo::kClockDeviation},
    {kModDvs, dvs::kSizeColumns},
    {kModDvs, dvs::kSizeRows},
    {kModDvs, dvs::kOrientationInfo},
    {kModMux, mux::kHasStatistics},
    {kModDvs, dvs::kHasStatistics},
    {kModDvs, dvs::kHasBackgroundActivityFilter},
}};
namespace probe_index {
inline constexpr std::size_t kLogicVersion = 0, kLogicPatch = 1, kChipId = 2, kDeviceIsMaster = 3, kLogicClock = 4,
                             kAdcClock = 5, kUsbClock = 6, kClockDeviation = 7, kColumns = 8, kRows = 9,
                             kOrientation = 10, kMuxHasStatistics = 11, kDvsHasStatistics = 12,
                             kDvsHasBackgroundActivityFilter = 13;
}  // namespace probe_index

/// The drop counters read once per second: MUX DVS dropped (high, low), DVS events dropped (high, low).
inline constexpr std::array<ParamAddress, 4> kStatisticsParams{{
    {kModMux, mux::kStatisticsDvsDropped},
    {kModMux, mux::kStatisticsDvsDropped + 1},
    {kModDvs, dvs::kStatisticsEventsDropped},
    {kModDvs, dvs::kStatisticsEventsDropped + 1},
}};

// ---- the fixed writes of the configuration and start sequence (docs/davis-protocol.md)
/// FPGA defaults for a DVS stream: no timestamp reset, drop on a USB stall, do not wait on it, no external AER.
inline constexpr std::array<ParamWrite, 5> kFpgaDefaults{{
    {kModMux, mux::kTimestampReset, 0},
    {kModMux, mux::kDropExtInputOnTransferStall, 1},
    {kModMux, mux::kDropDvsOnTransferStall, 1},
    {kModDvs, dvs::kWaitOnTransferStall, 0},
    {kModDvs, dvs::kExternalAerControl, 0},
}};
/// When the device has the filter: background activity on at 8 × 250 µs = 2 ms, refractory off (time 1).
inline constexpr std::array<ParamWrite, 4> kBackgroundActivityFilterOn{{
    {kModDvs, dvs::kFilterBackgroundActivity, 1},
    {kModDvs, dvs::kFilterBackgroundActivityTime, 8},
    {kModDvs, dvs::kFilterRefractoryPeriod, 0},
    {kModDvs, dvs::kFilterRefractoryPeriodTime, 1},
}};
/// IMU defaults when the IMU is asked for: divider 0, accel DLPF 1, ±4 g, gyro DLPF 1, ±500 °/s.
inline constexpr std::array<ParamWrite, 5> kImuDefaults{{
    {kModImu, imu::kSampleRateDivider, 0},
    {kModImu, imu::kAccelDlpf, 1},
    {kModImu, imu::kAccelFullScale, 1},
    {kModImu, imu::kGyroDlpf, 1},
    {kModImu, imu::kGyroFullScale, 1},
}};
/// All off, in this order (before the transfers start, and at stop).
inline constexpr std::array<ParamWrite, 10> kAllOff{{
    {kModDvs, dvs::kRun, 0},
    {kModAps, aps::kRun, 0},
    {kModImu, imu::kRunAccelerometer, 0},
    {kModImu, imu::kRunGyroscope, 0},
    {kModImu, imu::kRunTemperature, 0},
    {kModExtInput, extinput::kRunDetector, 0},
    {kModMux, mux::kRun, 0},
    {kModMux, mux::kTimestampRun, 0},
    {kModUsb, usb::kRun, 0},
    {kModMux, mux::kRunChip, 0},
}};
/// Powers the chip and its bias generator (then the biases settle for 200 ms).
inline constexpr ParamWrite kRunChip{kModMux, mux::kRunChip, 1};
/// USB, timestamp and multiplexer run (then 50 ms before the DVS starts).
inline constexpr std::array<ParamWrite, 3> kRunUsbTimestampMux{{
    {kModUsb, usb::kRun, 1},
    {kModMux, mux::kTimestampRun, 1},
    {kModMux, mux::kRun, 1},
}};
inline constexpr ParamWrite kRunDvs{kModDvs, dvs::kRun, 1};
inline constexpr ParamWrite kRunAps{kModAps, aps::kRun, 1};
inline constexpr std::array<ParamWrite, 3> kRunImu{{
    {kModImu, imu::kRunAccelerometer, 1},
    {kModImu, imu::kRunGyroscope, 1},
    {kModImu, imu::kRunTemperature, 1},
}};

// ---- one camera model's tables
/// A register of module 5 (a bias, or chip configuration at parameters ≥ 128) with its default.
struct NamedRegister {
  const char* name;
  std::uint8_t param;
  std::uint32_t value;
};

/// The chip configuration registers of module 5 that the DAVIS240C and the DAVIS346 share, with
/// the same parameter numbers and defaults (docs/davis-protocol.md): the multiplexers, the
/// calibration neuron and test pixel resets, AERnArow and UseAOut. Each model's table starts
/// with these.
inline constexpr std::array<NamedRegister, 13> kSharedChipConfig{{
    {"DigitalMux0", 128, 0},
    {"DigitalMux1", 129, 0},
    {"DigitalMux2", 130, 0},
    {"DigitalMux3", 131, 0},
    {"AnalogMux0", 132, 0},
    {"AnalogMux1", 133, 0},
    {"AnalogMux2", 134, 0},
    {"BiasMux0", 135, 0},
    {"ResetCalibNeuron", 136, 1},
    {"TypeNCalibNeuron", 137, 0},
    {"ResetTestPixel", 138, 1},
    {"AERnArow", 140, 0},
    {"UseAOut", 141, 0},
}};

/// `shared` followed by `own`: a model's register table built from the shared part.
template <std::size_t N, std::size_t M>
constexpr std::array<NamedRegister, N + M> joined(const std::array<NamedRegister, N>& shared,
                                                  const std::array<NamedRegister, M>& own) noexcept {
  std::array<NamedRegister, N + M> out{};
  for (std::size_t i = 0; i < N; ++i) out[i] = shared[i];
  for (std::size_t i = 0; i < M; ++i) out[N + i] = own[i];
  return out;
}

/// What differs between DAVIS models on the same FPGA logic: the chip, its array, its biases
/// and chip configuration (written in table order, biases first).
struct DavisModel {
  const char* name;       ///< "DAVIS240C"
  std::uint32_t chip_id;  ///< SYSINFO CHIP_IDENTIFIER
  std::uint16_t width;    ///< DVS columns
  std::uint16_t height;   ///< DVS rows
  std::span<const NamedRegister> biases;
  std::span<const NamedRegister> chip_config;
};

}  // namespace horizon::protocol::davis
