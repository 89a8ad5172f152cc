// horizon/runtime/simulated_world.hpp — simulated devices driven in real time by the reactor.
//
// SimulatedWorld holds the sim layer's disk profile, dualcopter plant, DAVIS240C
// camera model, USB transport model, AMT22 encoder models and flight-controller
// model, and advances them to the host clock (virtual µs = host ns since start
// / 1000). SimCamera steps the world on a timerfd every camera.sim.step_us,
// turns each delivered packet into DAVIS wire bytes (as the device would send
// them), decodes them with protocol::DavisWireDecoder like the real driver, and
// hands the packet on. SimMotorSink feeds commands to the flight-controller
// model, SimEncoder reads the encoder models. Reactor thread only.
#pragma once

#include <cstdint>
#include <memory>
#include <vector>

#include "horizon/events/event.hpp"
#include "horizon/protocol/davis_wire.hpp"
#include "horizon/runtime/config.hpp"
#include "horizon/runtime/devices.hpp"
#include "horizon/runtime/tick_timer.hpp"
#include "horizon/runtime/trace.hpp"
#include "horizon/sim/dualcopter_plant.hpp"
#include "horizon/sim/encoder_model.hpp"
#include "horizon/sim/event_camera.hpp"
#include "horizon/sim/flight_controller_model.hpp"
#include "horizon/sim/motion_profile.hpp"
#include "horizon/sim/transport_model.hpp"

namespace horizon::runtime {

struct WorldTruth {
  double body_rad = 0.0;
  double body_rate_rad_s = 0.0;
  double disk_rad = 0.0;
  double disk_rate_rad_s = 0.0;
  [[nodiscard]] double relative_rad() const noexcept { return body_rad - disk_rad; }
};

/// The sim layer's disk profile and plant for a config (the world below uses them, so can other rigs).
sim::ProfileSpec disk_profile_spec(const SceneSection& scene);
sim::PlantConfig plant_config(const DaemonConfig& config);

class SimulatedWorld {
 public:
  /// Throws std::invalid_argument (naming the field) on a bad config.
  explicit SimulatedWorld(const DaemonConfig& config);

  /// Sets virtual time 0 = host time start_ns.
  void start(std::int64_t start_ns);
  /// Advances plant, camera, transport and encoders to host time now_ns.
  void advance(std::int64_t now_ns);
  /// Next packet that has arrived by now (valid until the next call).
  [[nodiscard]] bool pop_ready(events::EventPacket& out);
  /// A motor command leaves the host now.
  void command(const protocol::MotorCommand& cmd, std::int64_t now_ns);

  [[nodiscard]] WorldTruth truth() const noexcept;
  [[nodiscard]] EncoderReading encoders() const noexcept;
  [[nodiscard]] std::int64_t virtual_us(std::int64_t host_ns) const noexcept { return (host_ns - start_ns_) / 1000; }
  [[nodiscard]] std::int64_t host_ns(std::int64_t virtual_us) const noexcept { return start_ns_ + virtual_us * 1000; }
  [[nodiscard]] std::int64_t start_ns() const noexcept { return start_ns_; }
  [[nodiscard]] const sim::CameraStats& camera_stats() const noexcept { return camera_.stats(); }

 private:
  sim::MotionProfile disk_;
  sim::DualcopterPlant plant_;
  sim::EventCamera camera_;
  sim::TransportModel transport_;
  sim::EncoderModel body_encoder_;
  sim::EncoderModel disk_encoder_;
  sim::DelayedFlightController fc_;
  std::vector<events::Event> buf_;
  std::int64_t start_ns_ = 0;
  double t_s_ = 0.0;
  std::int64_t now_ns_ = 0;
};

class SimCamera final : public CameraSource {
 public:
  SimCamera(boost::asio::io_context& io, SimulatedWorld& world, const DaemonConfig& config, TraceRing& trace);
  void start(PacketHandler on_packet, StateHandler on_state) override;
  void stop() override;
  [[nodiscard]] bool connected() const noexcept override { return running_; }
  [[nodiscard]] CameraCounters counters() const noexcept override { return counters_; }
  [[nodiscard]] std::string_view kind() const noexcept override { return "sim"; }
  void set_raw_tap(RawHandler tap) override { tap_ = std::move(tap); }

 private:
  void on_step(std::int64_t wake_ns);

  SimulatedWorld& world_;
  TraceRing& trace_;
  TickTimer timer_;
  PacketHandler on_packet_;
  RawHandler tap_;
  protocol::DavisWireEncoder encoder_;
  protocol::DavisWireDecoder decoder_;
  std::vector<std::byte> wire_;
  std::vector<events::Event> decoded_;
  CameraCounters counters_;
  std::uint64_t next_id_ = 1;
  bool running_ = false;
};

class SimMotorSink final : public MotorSink {
 public:
  explicit SimMotorSink(SimulatedWorld& world) : world_(world) {}
  void start() override {}
  void stop() override {}
  void send(const protocol::MotorCommand& cmd, std::uint64_t packet_id) noexcept override;
  [[nodiscard]] bool link_up() const noexcept override { return true; }
  [[nodiscard]] SinkCounters counters() const noexcept override { return counters_; }
  [[nodiscard]] std::string_view kind() const noexcept override { return "sim"; }

 private:
  SimulatedWorld& world_;
  SinkCounters counters_;
};

class SimEncoder final : public EncoderSource {
 public:
  explicit SimEncoder(const SimulatedWorld& world) : world_(world) {}
  EncoderReading read() noexcept override {
    ++counters_.reads;
    return world_.encoders();
  }
  [[nodiscard]] EncoderCounters counters() const noexcept override { return counters_; }
  [[nodiscard]] std::string_view kind() const noexcept override { return "sim"; }

 private:
  const SimulatedWorld& world_;
  EncoderCounters counters_;
};

}  // namespace horizon::runtime
