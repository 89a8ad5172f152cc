// tests/support/emulated_davis.cpp — the emulated DAVIS: descriptors, register model, paced event stream, faults.
#include "emulated_davis.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstring>
#include <exception>
#include <limits>
#include <numbers>

#include "horizon/io/event_reader.hpp"
#include "horizon/protocol/davis_registers.hpp"
#include "horizon/protocol/dvxplorer.hpp"

namespace horizon::test {
namespace pd = protocol::davis;
namespace {

constexpr std::uint32_t key(std::uint8_t module, std::uint16_t param) {
  return (static_cast<std::uint32_t>(module) << 16) | param;
}
constexpr std::size_t kChunkEvents = 64;  // events encoded at a time
constexpr std::int64_t kPassGapUs = 1000;

}  // namespace

EmulatedDavisModel davis240c_model() {
  EmulatedDavisModel m;
  m.name = "DAVIS240C";
  m.product = "DAVIS FX2";
  m.pid = pd::kPidFx2;
  m.bcd_device = 0x0004;
  m.logic_version = 18;
  m.logic_patch = 1;
  m.chip_id = 2;
  m.logic_clock_mhz = 80;
  m.adc_clock_mhz = 64;
  m.usb_clock_mhz = 30;
  m.clock_deviation_x1000 = 1000;
  m.columns = 240;
  m.rows = 180;
  return m;
}

EmulatedDavisModel davis346b_model() {
  EmulatedDavisModel m;
  m.name = "DAVIS346B";
  m.product = "DAVIS FX3";
  m.pid = pd::kPidFx3;
  m.bcd_device = 0x0006;
  m.logic_version = 18;
  m.logic_patch = 1;
  m.chip_id = 5;
  m.logic_clock_mhz = 104;
  m.adc_clock_mhz = 104;
  m.usb_clock_mhz = 80;
  m.clock_deviation_x1000 = 1008;
  m.columns = 346;
  m.rows = 260;
  return m;
}

bool EmulatedDavisModel::dvxplorer() const noexcept { return pid == protocol::dvxplorer::kPid; }

EmulatedDavisModel dvxplorer_lite_model() {
  return EmulatedDavisModel{.name = "DVXplorer Lite",
                            .product = "DVXplorer",
                            .pid = protocol::dvxplorer::kPid,
                            .bcd_device = 0x0008,
                            .logic_version = 18,
                            .logic_patch = 2,
                            .chip_id = protocol::dvxplorer::kChipDvxplorerLite,
                            .logic_clock_mhz = 104,
                            .adc_clock_mhz = 0,  // no APS
                            .usb_clock_mhz = 80,
                            .clock_deviation_x1000 = 1000,
                            .columns = 320,
                            .rows = 240,
                            .ba_filter = false};
}

EmulatedDavis::EmulatedDavis(EmulatedDavisModel model, std::string serial, std::vector<events::Event> recording,
                             double speed)
    : model_(std::move(model)),
      serial_(std::move(serial)),
      recording_(std::move(recording)),
      speed_(speed),
      encoder_(model_.dvxplorer() ? protocol::WireFormat::kDvxplorer : protocol::WireFormat::kDavis) {
  if (!recording_.empty())
    pass_us_ = static_cast<std::int64_t>(recording_.back().t_us - recording_.front().t_us) + kPassGapUs;
  reset_registers();
}

UsbDeviceIdentity EmulatedDavis::identity() const {
  UsbDeviceIdentity id;
  id.vid = pd::kVid;
  id.pid = model_.pid;
  id.bcd_device = model_.bcd_device;
  id.manufacturer = "iniVation";
  id.product = model_.product;
  id.serial = serial_;
  const bool fx3 = model_.pid != pd::kPidFx2;  // the DVXplorer has an FX3 too
  id.speed_mbps = fx3 ? 5000 : 480;
  id.descriptors = usb_device_descriptor(id.vid, id.pid, id.bcd_device);
  std::vector<std::uint8_t> eps = usb_bulk_endpoint(pd::kDataEndpoint, fx3 ? 1024 : 512);
  std::size_t n = 1;
  if (fx3) {  // the FX3's debug-message endpoint
    const auto dbg = usb_interrupt_endpoint(0x81, 64, 4);
    eps.insert(eps.begin(), dbg.begin(), dbg.end());
    n = 2;
  }
  const auto cfg = usb_config_descriptor(eps, n);
  id.descriptors.insert(id.descriptors.end(), cfg.begin(), cfg.end());
  return id;
}

void EmulatedDavis::reset_registers() {
  regs_.clear();
  regs_[key(pd::kModSysInfo, pd::sysinfo::kLogicVersion)] = model_.logic_version;
  regs_[key(pd::kModSysInfo, pd::sysinfo::kLogicPatch)] = model_.logic_patch;
  regs_[key(pd::kModSysInfo, pd::sysinfo::kChipIdentifier)] = model_.chip_id;
  regs_[key(pd::kModSysInfo, pd::sysinfo::kDeviceIsMaster)] = 1;
  regs_[key(pd::kModSysInfo, pd::sysinfo::kLogicClock)] = model_.logic_clock_mhz;
  regs_[key(pd::kModSysInfo, pd::sysinfo::kAdcClock)] = model_.adc_clock_mhz;
  regs_[key(pd::kModSysInfo, pd::sysinfo::kUsbClock)] = model_.usb_clock_mhz;
  regs_[key(pd::kModSysInfo, pd::sysinfo::kClockDeviation)] = model_.clock_deviation_x1000;
  regs_[key(pd::kModDvs, pd::dvs::kSizeColumns)] = model_.columns;
  regs_[key(pd::kModDvs, pd::dvs::kSizeRows)] = model_.rows;
  regs_[key(pd::kModDvs, pd::dvs::kOrientationInfo)] = model_.orientation;
  regs_[key(pd::kModMux, pd::mux::kHasStatistics)] = model_.statistics ? 1 : 0;
  regs_[key(pd::kModDvs, pd::dvs::kHasStatistics)] = model_.statistics ? 1 : 0;
  regs_[key(pd::kModDvs, pd::dvs::kHasBackgroundActivityFilter)] = model_.ba_filter ? 1 : 0;
  if (model_.dvxplorer()) {
    namespace x = protocol::dvxplorer;
    regs_.erase(key(pd::kModSysInfo, pd::sysinfo::kAdcClock));
    regs_.erase(key(pd::kModDvs, pd::dvs::kHasBackgroundActivityFilter));
    regs_[key(x::kModSensor, x::reg::kDigitalEnable)] = model_.sensor_digital_enable;
    regs_[key(x::kModSensor, x::reg::kSubsampleRatio)] = model_.sensor_subsample_ratio;
  }
  running_ = false;
  pending_.clear();
  next_ = 0;
  next_imu_ = 0;
  pass_ = 0;
  encoder_.reset_state();
}

void EmulatedDavis::set_imu(std::vector<io::ImuSample> imu) {
  const std::lock_guard lock(mutex_);
  imu_.clear();
  if (recording_.empty()) return;
  const auto first = static_cast<std::int64_t>(recording_.front().t_us);
  for (const io::ImuSample& s : imu) {
    const std::int64_t dt = static_cast<std::int64_t>(s.t_us) - first;
    if (dt >= 0 && dt < pass_us_) imu_.push_back(s);
  }
  std::stable_sort(imu_.begin(), imu_.end(), [](const auto& a, const auto& b) { return a.t_us < b.t_us; });
}

bool EmulatedDavis::imu_on() const {
  return read_reg(pd::kModImu, pd::imu::kRunAccelerometer) != 0 && read_reg(pd::kModImu, pd::imu::kRunGyroscope) != 0 &&
         read_reg(pd::kModImu, pd::imu::kRunTemperature) != 0;
}

// Physical units → the IMU's raw counts at the ranges the host configured (module 3).
protocol::WireImuSample EmulatedDavis::to_wire(const io::ImuSample& s, std::int64_t t_us) const {
  const bool bosch = model_.dvxplorer();
  protocol::WireImuSample w;
  w.t_us = t_us;
  w.bosch = bosch;
  w.accel_scale = static_cast<std::uint8_t>(read_reg(pd::kModImu, pd::imu::kAccelFullScale) & 3U);
  w.gyro_scale = static_cast<std::uint8_t>(read_reg(pd::kModImu, pd::imu::kGyroFullScale) & (bosch ? 7U : 3U));
  const double per_g = 16384.0 / (1 << w.accel_scale);
  const double per_dps = bosch ? 16.4 * (1 << w.gyro_scale) : 131.0 / (1 << w.gyro_scale);
  const auto raw = [](double v) {
    if (!std::isfinite(v)) return std::int16_t{0};
    return static_cast<std::int16_t>(std::clamp(std::lround(v), -32768L, 32767L));
  };
  for (std::size_t a = 0; a < 3; ++a) {
    w.accel_raw[a] = raw(s.accel_g[a] * per_g);
    w.gyro_raw[a] = raw(s.gyro_dps[a] * per_dps);
  }
  w.temperature_raw = bosch ? raw((s.temperature_c - 23.0) * 512.0) : raw((s.temperature_c - 35.0) * 340.0);
  return w;
}

// ---- control requests ------------------------------------------------------------------

UsbReply EmulatedDavis::control(const UsbSetup& setup, std::span<std::uint8_t> data) {
  std::unique_lock lock(mutex_);
  ++control_requests_;
  if (take(DavisFault::kControlTimeout)) return {UsbStatus::kPending, 0};
  if (take(DavisFault::kControlStall)) return {UsbStatus::kStall, 0};
  UsbReply r;
  if (usb_standard_request(identity(), setup, data, r)) return r;
  return vendor(setup, data);
}

UsbReply EmulatedDavis::vendor(const UsbSetup& s, std::span<std::uint8_t> data) {
  const bool config = s.request == pd::kRequestConfig;
  if (s.request_type == pd::kRequestTypeOut && config) {
    if (data.size() != pd::kValueBytes) return {UsbStatus::kStall, 0};
    // wIndex is 16 bits: a DVXplorer sensor register in module 5, else an 8-bit parameter.
    if (!model_.dvxplorer() && s.index > 0xFF) return {UsbStatus::kStall, 0};
    write_reg(false, static_cast<std::uint8_t>(s.value), s.index, pd::be32(data.data()));
    return {UsbStatus::kOk, 0};
  }
  if (s.request_type == pd::kRequestTypeIn && config) {
    if (data.size() != pd::kValueBytes) return {UsbStatus::kStall, 0};
    const auto module = static_cast<std::uint8_t>(s.value);
    const std::uint16_t param = s.index;
    reads_.emplace_back(module, param);
    const std::uint32_t v = take(DavisFault::kGarbageProbe) ? 0xFFFFFFFFU : read_reg(module, param);
    pd::put_be32(v, data.data());
    return {UsbStatus::kOk, pd::kValueBytes};
  }
  if (s.request_type == pd::kRequestTypeOut && s.request == pd::kRequestConfigMultiple) {
    const std::size_t n = s.value;
    if (n == 0 || n > pd::kMaxRecords || s.index != 0 || data.size() != n * pd::kRecordBytes)
      return {UsbStatus::kStall, 0};
    for (std::size_t i = 0; i < n; ++i) {
      const pd::ParamWrite w = pd::decode_record(data, i);
      write_reg(true, w.module, w.param, w.value);
    }
    return {UsbStatus::kOk, 0};
  }
  return {UsbStatus::kStall, 0};  // unknown vendor request
}

void EmulatedDavis::write_reg(bool multi, std::uint8_t module, std::uint16_t param, std::uint32_t value) {
  writes_.push_back({multi, module, param, value,
                     std::chrono::duration_cast<std::chrono::nanoseconds>(Clock::now().time_since_epoch()).count()});
  if (module == pd::kModSysInfo) return;  // read-only
  if (module == pd::kModDvs && param <= pd::dvs::kOrientationInfo) return;
  const bool was = run_bits();
  regs_[key(module, param)] = value;
  const bool now = run_bits();
  if (now && !was) {  // the stream starts: timestamp reset first, then the recording from its start
    running_ = true;
    t0_ = Clock::now();
    pending_.clear();
    encoder_.reset_state();
    next_ = 0;
    next_imu_ = 0;
    pass_ = 0;
  } else if (!now && was) {
    running_ = false;
    pending_.clear();  // the FPGA's buffers are not sent once the multiplexer stops
  }
}

std::uint32_t EmulatedDavis::read_reg(std::uint8_t module, std::uint16_t param) const {
  if (module == pd::kModMux && param == pd::mux::kStatisticsDvsDropped)
    return static_cast<std::uint32_t>(mux_dropped_ >> 32);
  if (module == pd::kModMux && param == pd::mux::kStatisticsDvsDropped + 1)
    return static_cast<std::uint32_t>(mux_dropped_);
  if (module == pd::kModDvs && param == pd::dvs::kStatisticsEventsDropped)
    return static_cast<std::uint32_t>(dvs_dropped_ >> 32);
  if (module == pd::kModDvs && param == pd::dvs::kStatisticsEventsDropped + 1)
    return static_cast<std::uint32_t>(dvs_dropped_);
  const auto it = regs_.find(key(module, param));
  return it == regs_.end() ? 0 : it->second;
}

bool EmulatedDavis::run_bits() const {
  const auto on = [this](std::uint8_t m, std::uint16_t p) { return read_reg(m, p) != 0; };
  const bool fpga = on(pd::kModMux, pd::mux::kRunChip) && on(pd::kModUsb, pd::usb::kRun) &&
                    on(pd::kModMux, pd::mux::kTimestampRun) && on(pd::kModMux, pd::mux::kRun) &&
                    on(pd::kModDvs, pd::dvs::kRun);
  namespace x = protocol::dvxplorer;
  return fpga && (!model_.dvxplorer() || read_reg(x::kModSensor, x::reg::kControlMode) == x::kModeStream);
}

bool EmulatedDavis::take(DavisFault f) {
  const auto it = faults_.find(f);
  if (it == faults_.end() || it->second <= 0) return false;
  --it->second;
  return true;
}

// ---- the event stream ------------------------------------------------------------------

void EmulatedDavis::refill(std::size_t want) {
  if (recording_.empty()) return;
  const double elapsed_us = std::chrono::duration<double, std::micro>(Clock::now() - t0_).count() * speed_;
  const std::int64_t first = static_cast<std::int64_t>(recording_.front().t_us);
  std::array<events::Event, kChunkEvents> chunk{};
  std::array<std::byte, kChunkEvents * 2 * protocol::DavisWireEncoder::kMaxFixedWordsPerEvent + 64> buf{};
  const bool imu = imu_on();
  while (pending_.size() < want) {
    const std::int64_t shift = static_cast<std::int64_t>(pass_) * pass_us_;
    // The next IMU sample of this pass: the events up to its time go first, then the sample,
    // so the word stream stays in time order.
    const std::int64_t t_imu = next_imu_ < imu_.size() ? static_cast<std::int64_t>(imu_[next_imu_].t_us) - first + shift
                                                       : std::numeric_limits<std::int64_t>::max();
    std::size_t n = 0;
    while (n < chunk.size() && next_ + n < recording_.size()) {
      events::Event e = recording_[next_ + n];
      // The camera clock starts at 0 with the stream: the recording's times, shifted.
      e.t_us = static_cast<events::CameraTimeUs>(static_cast<std::int64_t>(e.t_us) - first + shift);
      if (static_cast<double>(e.t_us) > elapsed_us || static_cast<std::int64_t>(e.t_us) > t_imu) break;
      chunk[n++] = e;
    }
    if (n > 0) {
      const auto r = encoder_.encode(std::span<const events::Event>(chunk.data(), n), buf);
      if (r.items_consumed == 0) return;
      const auto* b = reinterpret_cast<const std::uint8_t*>(buf.data());
      pending_.insert(pending_.end(), b, b + r.bytes_written);
      events_encoded_ += r.items_consumed;
      next_ += r.items_consumed;
    } else if (next_imu_ < imu_.size() && static_cast<double>(t_imu) <= elapsed_us) {
      if (imu) {  // the IMU runs: the sample goes out; else it passes unsent
        const protocol::WireImuSample w = to_wire(imu_[next_imu_], t_imu);
        const auto r = encoder_.encode_imu(std::span<const protocol::WireImuSample>(&w, 1), buf);
        if (r.items_consumed == 0) return;
        const auto* b = reinterpret_cast<const std::uint8_t*>(buf.data());
        pending_.insert(pending_.end(), b, b + r.bytes_written);
        ++imu_sent_;
      }
      ++next_imu_;
    } else if (next_ < recording_.size() || next_imu_ < imu_.size()) {
      return;  // nothing due yet
    }
    if (next_ >= recording_.size() && next_imu_ >= imu_.size()) {  // the pass is over: the next one
      next_ = 0;
      next_imu_ = 0;
      ++pass_;
    }
  }
}

UsbReply EmulatedDavis::bulk_in(std::uint8_t endpoint, std::span<std::uint8_t> buffer) {
  std::unique_lock lock(mutex_);
  if (endpoint != pd::kDataEndpoint) return {UsbStatus::kPending, 0};
  if (take(DavisFault::kStall)) return {UsbStatus::kStall, 0};
  if (take(DavisFault::kOverflow)) return {UsbStatus::kOverflow, buffer.size()};
  if (take(DavisFault::kBusError)) return {UsbStatus::kError, 0};
  if (!running_) return {UsbStatus::kPending, 0};
  if (take(DavisFault::kZeroLength)) {
    ++data_transfers_;
    return {UsbStatus::kOk, 0};
  }
  refill(buffer.size());
  if (pending_.empty()) return {UsbStatus::kPending, 0};
  std::size_t n = std::min(pending_.size(), buffer.size());
  if (take(DavisFault::kShortPackets)) n = std::min<std::size_t>(n, 2);
  std::memcpy(buffer.data(), pending_.data(), n);
  pending_.erase(pending_.begin(), pending_.begin() + static_cast<std::ptrdiff_t>(n));
  bytes_sent_ += n;
  ++data_transfers_;
  if (pending_.empty()) events_sent_ = events_encoded_;
  return {UsbStatus::kOk, n};
}

void EmulatedDavis::clear_halt(std::uint8_t endpoint) {
  const std::lock_guard lock(mutex_);
  if (endpoint == pd::kDataEndpoint) ++clear_halts_;
}

// ---- inspection ------------------------------------------------------------------------

std::vector<EmulatedDavis::Write> EmulatedDavis::writes() const {
  const std::lock_guard lock(mutex_);
  return writes_;
}
std::uint64_t EmulatedDavis::control_requests() const {
  const std::lock_guard lock(mutex_);
  return control_requests_;
}
std::vector<std::pair<std::uint8_t, std::uint16_t>> EmulatedDavis::reads() const {
  const std::lock_guard lock(mutex_);
  return reads_;
}
std::uint32_t EmulatedDavis::reg(std::uint8_t module, std::uint16_t param) const {
  const std::lock_guard lock(mutex_);
  return read_reg(module, param);
}
void EmulatedDavis::set_drop_counters(std::uint64_t mux_dvs_dropped, std::uint64_t dvs_events_dropped) {
  const std::lock_guard lock(mutex_);
  mux_dropped_ = mux_dvs_dropped;
  dvs_dropped_ = dvs_events_dropped;
}
bool EmulatedDavis::streaming() const {
  const std::lock_guard lock(mutex_);
  return running_;
}
std::uint64_t EmulatedDavis::events_sent() const {
  const std::lock_guard lock(mutex_);
  return events_sent_;
}
std::uint64_t EmulatedDavis::imu_sent() const {
  const std::lock_guard lock(mutex_);
  return imu_sent_;
}
std::uint64_t EmulatedDavis::bytes_sent() const {
  const std::lock_guard lock(mutex_);
  return bytes_sent_;
}
std::uint64_t EmulatedDavis::data_transfers() const {
  const std::lock_guard lock(mutex_);
  return data_transfers_;
}
std::uint64_t EmulatedDavis::clear_halts() const {
  const std::lock_guard lock(mutex_);
  return clear_halts_;
}
void EmulatedDavis::inject(DavisFault fault, int count) {
  const std::lock_guard lock(mutex_);
  faults_[fault] += count;
}
int EmulatedDavis::pending(DavisFault fault) const {
  const std::lock_guard lock(mutex_);
  const auto it = faults_.find(fault);
  return it == faults_.end() ? 0 : it->second;
}
void EmulatedDavis::power_cycle() {
  const std::lock_guard lock(mutex_);
  reset_registers();
}

std::vector<events::Event> read_recording_events(const std::string& path) {
  std::vector<events::Event> out;
  try {
    auto reader = io::open_reader(path);
    io::Batch b;
    while (reader->next(b) == io::ReadStatus::kOk) out.insert(out.end(), b.events.begin(), b.events.end());
  } catch (const std::exception&) {
    out.clear();
  }
  return out;
}

std::vector<io::ImuSample> read_recording_imu(const std::string& path) {
  std::vector<io::ImuSample> out;
  try {
    auto reader = io::open_reader(path);
    io::Batch b;
    while (reader->next(b) == io::ReadStatus::kOk) out.insert(out.end(), b.imu.begin(), b.imu.end());
  } catch (const std::exception&) {
    out.clear();
  }
  return out;
}

std::vector<io::ImuSample> synthetic_imu(events::CameraTimeUs first_t_us, events::CameraTimeUs last_t_us,
                                         double rate_hz) {
  std::vector<io::ImuSample> out;
  const double period_us = 1e6 / rate_hz;
  constexpr double kTwoPi = 2.0 * std::numbers::pi;
  for (std::size_t k = 0;; ++k) {
    const auto t = first_t_us + static_cast<events::CameraTimeUs>(std::llround(static_cast<double>(k) * period_us));
    if (t > last_t_us) break;
    const double s = static_cast<double>(t - first_t_us) * 1e-6;
    io::ImuSample m;
    m.t_us = t;
    m.accel_g = {static_cast<float>(0.3 * std::sin(kTwoPi * 1.1 * s)),
                 static_cast<float>(-1.0 + 0.2 * std::cos(kTwoPi * 0.7 * s)),
                 static_cast<float>(0.1 * std::sin(kTwoPi * 2.3 * s + 0.5))};
    m.gyro_dps = {static_cast<float>(120.0 * std::sin(kTwoPi * 0.9 * s)),
                  static_cast<float>(-80.0 * std::cos(kTwoPi * 1.7 * s)),
                  static_cast<float>(350.0 * std::sin(kTwoPi * 0.4 * s + 1.0))};
    m.temperature_c = static_cast<float>(30.0 + 5.0 * std::sin(kTwoPi * 0.2 * s));
    out.push_back(m);
  }
  return out;
}

}  // namespace horizon::test
