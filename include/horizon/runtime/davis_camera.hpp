// horizon/runtime/davis_camera.hpp — a DAVIS or DVXplorer camera over USB, as a CameraSource: its lifecycle.
//
// DavisCamera finds the camera through a DavisPort (VID 0x152A, PID 0x841B FX2 / 0x841A FX3 /
// 0x8419 DVXplorer, optional serial), reads the probe registers and checks the device, runs the configuration
// and start sequence (davis_start_steps(): biases, DVS on, APS/IMU off unless asked, the
// early-packet delay from the config), keeps N bulk transfers on 0x82 cycling through a
// DavisStream (decode, arrival stamps, shedding, clock mapping), reads the device's drop
// statistics once per second, and follows the driver's state table: missing → opening →
// streaming → lost → waiting, reported through the StateHandler; a lost camera comes back on
// hotplug (or a reactor-timer rescan). The pieces: davis_protocol.hpp (pure: requests,
// sequence, states), davis_stream.hpp (transfers), davis_port.hpp (the USB seam; the libusb
// port is make_libusb_davis_port()). Reactor thread only. Facts: docs/davis-protocol.md;
// behaviour: docs/davis-driver.md.
#pragma once

#include <array>
#include <boost/asio/io_context.hpp>
#include <boost/asio/steady_timer.hpp>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <utility>
#include <vector>

#include "horizon/runtime/clock_mapping.hpp"
#include "horizon/runtime/config.hpp"
#include "horizon/runtime/davis_port.hpp"
#include "horizon/runtime/davis_protocol.hpp"
#include "horizon/runtime/davis_stream.hpp"
#include "horizon/runtime/devices.hpp"
#include "horizon/runtime/trace.hpp"

namespace horizon::runtime {

/// Device statistics read once per second while streaming (cumulative for this connection).
struct DavisDeviceStats {
  std::uint64_t mux_dvs_dropped = 0;     ///< MUX STATISTICS_DVS_DROPPED (0,83/84): dropped on USB stall
  std::uint64_t dvs_events_dropped = 0;  ///< DVS STATISTICS_EVENTS_DROPPED (1,85/86)
  std::uint64_t reads = 0;
};

class DavisCamera final : public CameraSource {
 public:
  /// Uses the libusb port.
  DavisCamera(boost::asio::io_context& io, const DavisSection& section, TraceRing& trace);
  /// Uses `port` (tests drive a fake one).
  DavisCamera(boost::asio::io_context& io, const DavisSection& section, TraceRing& trace,
              std::unique_ptr<DavisPort> port);
  ~DavisCamera() override;
  DavisCamera(const DavisCamera&) = delete;
  DavisCamera& operator=(const DavisCamera&) = delete;

  void start(PacketHandler on_packet, StateHandler on_state) override;
  void stop() override;
  [[nodiscard]] bool connected() const noexcept override { return state_ == DavisState::kStreaming; }
  [[nodiscard]] CameraCounters counters() const noexcept override;
  [[nodiscard]] std::string_view kind() const noexcept override { return "davis"; }
  void set_raw_tap(RawHandler tap) override { stream_.set_raw_tap(std::move(tap)); }
  /// The IMU samples decoded from each transfer (with `camera.davis.imu = true`), after its
  /// events; set before start().
  void set_imu_handler(DavisStream::ImuHandler h) { stream_.set_imu_handler(std::move(h)); }
  /// Load shedding of stale transfers (on by default, stale after 3 ms).
  void set_shedding(const ShedConfig& c) noexcept override { stream_.set_shedding(c); }
  /// DAVIS240C, the serial and size of the device last opened, davis_config_pairs().
  [[nodiscard]] std::optional<CameraDescription> device_description() const override;
  /// The DVS size the probe read (invertXY applied); nullopt before the first probe.
  [[nodiscard]] std::optional<events::SensorGeometry> geometry() const override;

  [[nodiscard]] DavisState state() const noexcept { return state_; }
  /// The device last opened (valid once streaming).
  [[nodiscard]] const DavisDeviceInfo& info() const noexcept { return info_; }
  [[nodiscard]] const std::string& last_message() const noexcept { return last_message_; }
  [[nodiscard]] const DavisStream& stream() const noexcept { return stream_; }
  [[nodiscard]] const ClockMapping& mapping() const noexcept { return stream_.mapping(); }
  [[nodiscard]] const DavisDeviceStats& device_stats() const noexcept { return stats_; }
  [[nodiscard]] bool hotplug() const noexcept { return hotplug_; }
  /// Capture-header pairs for the current device (davis_config_pairs()).
  [[nodiscard]] std::vector<std::pair<std::string, std::string>> config_pairs() const {
    return davis_config_pairs(section_, info_);
  }

 private:
  void on_event(DavisEvent e);
  void report(bool connected, const std::string& message);
  void scan();
  void arm_rescan();
  void probe(std::size_t index);
  void configure();
  void run_step(std::size_t index);
  void start_transfers(std::size_t index);
  void on_streaming();
  void read_stats(std::size_t index);
  void arm_stats();
  void fail(const std::string& message, bool device_gone);
  void finish_loss();
  void check_drained();
  void on_transfer(std::size_t slot, DavisTransferStatus status, std::span<const std::byte> bytes,
                   std::int64_t arrival_ns);
  [[nodiscard]] std::string device_name() const;

  boost::asio::io_context& io_;
  DavisSection section_;
  std::unique_ptr<DavisPort> port_;
  DavisStream stream_;
  boost::asio::steady_timer step_timer_;
  boost::asio::steady_timer rescan_timer_;
  boost::asio::steady_timer stats_timer_;
  StateHandler on_state_;
  DavisState state_ = DavisState::kStopped;
  DavisDeviceInfo info_;
  std::vector<DavisStep> steps_;
  std::vector<davis::ControlRequest> probe_requests_;
  std::vector<std::uint32_t> probe_values_;
  std::array<std::uint32_t, 4> stats_words_{};
  DavisDeviceStats stats_;
  std::uint64_t earlier_drops_ = 0;  // device drops of earlier connections
  std::uint64_t disconnects_ = 0;
  std::uint64_t epoch_ = 0;  // bumped on every loss: stale completions are ignored
  std::string last_message_;
  std::string reported_message_;
  std::shared_ptr<int> alive_ = std::make_shared<int>(0);  // guards posted handlers
  bool reported_ = false;
  bool reported_connected_ = false;
  bool hotplug_ = false;
  bool gone_ = false;  // last failure: the device disappeared (wait for hotplug)
  bool running_ = false;
};

}  // namespace horizon::runtime
