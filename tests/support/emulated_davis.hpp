// tests/support/emulated_davis.hpp — a DAVIS camera's USB side, for the real driver to talk to.
//
// EmulatedDavis is the device behind the cable (a UsbFunction, usb_function.hpp): its
// descriptors and strings, a register model answering the vendor requests of
// docs/davis-protocol.md (0xBF write and read of one (module, parameter) register, the 0xC2
// multi-write; SYSINFO, DVS size and flags read-only; the drop-statistics counters), and the
// event stream on bulk IN 0x82: a recording encoded with protocol::DavisWireEncoder, handed
// out at the recording's pace (or `speed` times faster) from the moment the run bits are set,
// looping with the camera clock running on. A faults knob makes the next transfers or requests
// stall, babble, fail, come back short, empty or late, or answer with garbage. Under umockdev
// (umockdev_usb.hpp) the unmodified libusb driver talks to it; without a testbed it is a plain
// object tests can drive directly. What it checks and answers is in docs/davis-driver.md
// ("The emulated camera").
//
// A DVXplorer model (PID 0x8419) also answers module 5 as its sensor's 16-bit registers, streams
// in the DVXplorer's event format, and starts only once the sensor's CONTROL_MODE is "stream".
//
// IMU samples (set_imu(): a recording's, or synthetic_imu()) are streamed interleaved with the
// events in time order while the three IMU run bits are set, quantised with the ranges the host
// wrote (module 3) and sent with the scale byte of the model's IMU (InvenSense on a DAVIS, the
// DVXplorer's Bosch part with its axes turned).
//
// Threads: control() / bulk_in() run on umockdev's worker thread; the inspection calls lock.
#pragma once

#include <chrono>
#include <cstddef>
#include <cstdint>
#include <map>
#include <mutex>
#include <string>
#include <utility>
#include <vector>

#include "horizon/events/event.hpp"
#include "horizon/io/event_reader.hpp"
#include "horizon/protocol/davis_wire.hpp"
#include "usb_function.hpp"

namespace horizon::test {

/// What one camera model reports (descriptors and read-only registers).
struct EmulatedDavisModel {
  std::string name;              ///< "DAVIS240C"
  std::string product;           ///< iProduct string
  std::uint16_t pid = 0;         ///< 0x841B FX2 / 0x841A FX3 / 0x8419 DVXplorer
  std::uint16_t bcd_device = 0;  ///< low byte = firmware version
  std::uint32_t logic_version = 18;
  std::uint32_t logic_patch = 1;
  std::uint32_t chip_id = 0;
  std::uint32_t logic_clock_mhz = 0;
  std::uint32_t adc_clock_mhz = 0;
  std::uint32_t usb_clock_mhz = 0;
  std::uint32_t clock_deviation_x1000 = 1000;
  std::uint16_t columns = 0;
  std::uint16_t rows = 0;
  std::uint32_t orientation = 0;  ///< DVS ORIENTATION_INFO
  bool statistics = true;         ///< MUX and DVS HAS_STATISTICS
  bool ba_filter = true;          ///< DVS HAS_BACKGROUND_ACTIVITY_FILTER
  /// DVXplorer: the sensor's DIGITAL_ENABLE and SUBSAMPLE_RATIO at power-up (module 5).
  std::uint8_t sensor_digital_enable = 0x01;
  std::uint8_t sensor_subsample_ratio = 0xC0;
  [[nodiscard]] bool dvxplorer() const noexcept;
};

/// The DAVIS240C on an FX2 board: firmware 4, logic 18.1, chip 2, USB clock 30 MHz, 240 × 180.
EmulatedDavisModel davis240c_model();
/// The DAVIS346B on an FX3 board: firmware 6, logic 18.1, chip 5, USB clock 80 MHz × 1.008, 346 × 260.
EmulatedDavisModel davis346b_model();

/// A DVXplorer Lite (FX3 board, PID 0x8419): firmware 8, logic 18.2, chip 19, USB clock 80 MHz, 320 × 240.
EmulatedDavisModel dvxplorer_lite_model();

/// What the faults knob can do to the next transfers / requests.
enum class DavisFault : std::uint8_t {
  kStall,           ///< the next bulk IN transfer ends with STALL
  kOverflow,        ///< the next bulk IN transfer babbles (overflow)
  kBusError,        ///< the next bulk IN transfer ends with a bus error
  kShortPackets,    ///< the next transfers carry at most one 16-bit word each (data unchanged)
  kZeroLength,      ///< the next transfers complete with 0 bytes (data held back)
  kControlTimeout,  ///< the next control request is never answered (the host times out)
  kGarbageProbe,    ///< the next register reads answer 0xFFFFFFFF (a confused device)
  kControlStall,    ///< the next control request is stalled
};

class EmulatedDavis : public UsbFunction {
 public:
  /// `recording`: the events to stream (camera time order), shifted so the first is at camera
  /// time 0; looped, each pass `span + 1 ms` later.
  EmulatedDavis(EmulatedDavisModel model, std::string serial, std::vector<events::Event> recording, double speed = 1.0);

  UsbReply control(const UsbSetup& setup, std::span<std::uint8_t> data) override;
  UsbReply bulk_in(std::uint8_t endpoint, std::span<std::uint8_t> buffer) override;
  void clear_halt(std::uint8_t endpoint) override;

  [[nodiscard]] UsbDeviceIdentity identity() const;
  /// The recording's event as the camera sends it in the first pass: its time minus the first
  /// event's (the camera clock starts at 0 with the stream).
  [[nodiscard]] events::Event as_sent(const events::Event& e) const noexcept {
    events::Event c = e;
    c.t_us = recording_.empty() ? e.t_us : e.t_us - recording_.front().t_us;
    return c;
  }
  [[nodiscard]] const EmulatedDavisModel& model() const noexcept { return model_; }

  /// The IMU samples to stream with the events (recording time, physical units); those outside
  /// the recording's pass (before its first event or 1 ms or more after its last) are left out.
  /// Call before the stream starts.
  void set_imu(std::vector<io::ImuSample> imu);
  /// The samples kept, in recording time.
  [[nodiscard]] const std::vector<io::ImuSample>& imu() const noexcept { return imu_; }
  /// A sample as the camera sends it in the first pass (time as as_sent(); values unquantised).
  [[nodiscard]] io::ImuSample as_sent(const io::ImuSample& s) const noexcept {
    io::ImuSample c = s;
    if (!recording_.empty()) c.t_us = s.t_us - recording_.front().t_us;
    return c;
  }
  /// IMU samples put on the wire so far.
  [[nodiscard]] std::uint64_t imu_sent() const;

  /// One register write as the device saw it, in arrival order.
  struct Write {
    bool multi = false;  ///< part of a 0xC2 request
    std::uint8_t module = 0;
    std::uint16_t param = 0;  ///< a DVXplorer sensor register (module 5) is 16 bits
    std::uint32_t value = 0;
    std::int64_t t_ns = 0;  ///< CLOCK_MONOTONIC when the device got it
  };
  [[nodiscard]] std::vector<Write> writes() const;
  /// Control requests seen (standard + vendor), and the vendor reads.
  [[nodiscard]] std::uint64_t control_requests() const;
  [[nodiscard]] std::vector<std::pair<std::uint8_t, std::uint16_t>> reads() const;
  /// The register's current value (0 when never written).
  [[nodiscard]] std::uint32_t reg(std::uint8_t module, std::uint16_t param) const;
  /// The drop counters the device reports (MUX DVS dropped, DVS events dropped).
  void set_drop_counters(std::uint64_t mux_dvs_dropped, std::uint64_t dvs_events_dropped);

  /// True while the run bits (chip, USB, timestamp, multiplexer, DVS) are all set.
  [[nodiscard]] bool streaming() const;
  /// Events handed to the host so far (whole passes and the current one), and bytes.
  [[nodiscard]] std::uint64_t events_sent() const;
  [[nodiscard]] std::uint64_t bytes_sent() const;
  /// Bulk IN transfers answered with data / with nothing, halts cleared.
  [[nodiscard]] std::uint64_t data_transfers() const;
  [[nodiscard]] std::uint64_t clear_halts() const;

  /// Arms `fault` for the next `count` transfers (or requests, or reads).
  void inject(DavisFault fault, int count = 1);
  /// Pending faults of that kind not yet used.
  [[nodiscard]] int pending(DavisFault fault) const;
  /// A power cycle (unplug + plug): registers back to their reset values, the stream restarts
  /// from the first event of the recording with a timestamp reset. The write log is kept.
  void power_cycle();

 private:
  using Clock = std::chrono::steady_clock;
  UsbReply vendor(const UsbSetup& setup, std::span<std::uint8_t> data);
  void write_reg(bool multi, std::uint8_t module, std::uint16_t param, std::uint32_t value);
  [[nodiscard]] std::uint32_t read_reg(std::uint8_t module, std::uint16_t param) const;
  [[nodiscard]] bool run_bits() const;
  bool take(DavisFault f);
  void refill(std::size_t want);
  void reset_registers();
  [[nodiscard]] bool imu_on() const;
  [[nodiscard]] protocol::WireImuSample to_wire(const io::ImuSample& s, std::int64_t t_us) const;

  EmulatedDavisModel model_;
  std::string serial_;
  std::vector<events::Event> recording_;
  std::vector<io::ImuSample> imu_;
  double speed_;
  std::int64_t pass_us_ = 0;

  mutable std::mutex mutex_;
  std::map<std::uint32_t, std::uint32_t> regs_;
  std::vector<Write> writes_;
  std::vector<std::pair<std::uint8_t, std::uint16_t>> reads_;
  std::uint64_t control_requests_ = 0;
  std::uint64_t mux_dropped_ = 0;
  std::uint64_t dvs_dropped_ = 0;
  std::map<DavisFault, int> faults_;

  bool running_ = false;
  Clock::time_point t0_{};
  protocol::DavisWireEncoder encoder_;
  std::vector<std::uint8_t> pending_;  // encoded, not sent yet
  std::size_t next_ = 0;               // next event of the current pass
  std::size_t next_imu_ = 0;           // next IMU sample of the current pass
  std::uint64_t imu_sent_ = 0;
  std::uint64_t pass_ = 0;
  std::uint64_t events_sent_ = 0;
  std::uint64_t events_encoded_ = 0;
  std::uint64_t bytes_sent_ = 0;
  std::uint64_t data_transfers_ = 0;
  std::uint64_t clear_halts_ = 0;
};

/// The events of a recording (all of them), or empty when it cannot be read.
std::vector<events::Event> read_recording_events(const std::string& path);
/// The IMU samples of a recording (all of them), or empty when it has none or cannot be read.
std::vector<io::ImuSample> read_recording_imu(const std::string& path);
/// A deterministic IMU stream for a recording without one: `rate_hz` samples from first_t_us
/// to last_t_us, slow sinusoids around 1 g down the camera's Y axis (within ±2 g, ±400 °/s,
/// 25-40 °C), different on every axis.
std::vector<io::ImuSample> synthetic_imu(events::CameraTimeUs first_t_us, events::CameraTimeUs last_t_us,
                                         double rate_hz);

}  // namespace horizon::test
